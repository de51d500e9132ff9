// What an EasyRegSession connects to and how it behaves; plain fields, set before Start().
namespace EasyReg.Client
{
    public enum SessionRole
    {
        /// <summary>Streams FRAMEs (one headset session at a time on a server).</summary>
        Headset,
        /// <summary>Display only: receives the current session's POSE/STATUS, may send ROI/COMMAND/PING.</summary>
        Viewer,
    }

    public sealed class SessionOptions
    {
        public string Host = "127.0.0.1";
        public int Port = 9100;
        /// <summary>Required by a server that listens beyond loopback; "" otherwise.</summary>
        public string Token = "";
        public string Device = "";
        public string App = "EasyReg.Client";
        public SessionRole Role = SessionRole.Headset;
        /// <summary>Headset only: the device's camera block (CameraBlock class), or null for the server's camera.</summary>
        public byte[] CameraBlock;
        /// <summary>Headset only: T_rig_camera, mm (AHAT camera → rig), or null (identity).</summary>
        public RigidPose? RigCamera;

        /// <summary>
        /// Reconnect after an ERROR or a dropped connection; never after Stop, nor after auth_failed,
        /// unexpected_message or malformed (retrying cannot fix them).
        /// </summary>
        public bool Reconnect = true;
        /// <summary>First reconnect delay; doubles per failed attempt up to MaxReconnectDelayMs, back to this after a WELCOME.</summary>
        public int ReconnectDelayMs = 1000;
        public int MaxReconnectDelayMs = 10000;
        /// <summary>PING period while connected; the server closes a client silent for 10 s. 0 disables.</summary>
        public int PingIntervalMs = 2000;
        /// <summary>TCP connect, and then HELLO → WELCOME, each within this.</summary>
        public int ConnectTimeoutMs = 5000;
        /// <summary>A send blocked this long (the server is not reading) closes the connection.</summary>
        public int SendTimeoutMs = 2000;
        /// <summary>
        /// Close when the server sends nothing for this long after WELCOME (PONGs answer our PINGs, so
        /// a live server is never this quiet); 0 = wait forever.
        /// </summary>
        public int ServerSilenceTimeoutMs = 10000;

        /// <summary>
        /// True: events are queued and raised by Poll() on the caller's thread (Unity's main thread).
        /// False: raised on the session's reader thread as they arrive.
        /// </summary>
        public bool DeliverOnCallerThread = true;
        /// <summary>
        /// With DeliverOnCallerThread, at most this many unpolled events: beyond it the oldest queued
        /// POSE/STATUS/PONG is dropped for the new one (counted in DroppedEvents).
        /// </summary>
        public int MaxQueuedEvents = 1024;
    }

    public sealed class DisconnectInfo
    {
        /// <summary>A sentence for logs and the user.</summary>
        public string Reason;
        /// <summary>The server's ERROR code when the server ended the connection with one.</summary>
        public ErrorCode? Error;
        /// <summary>The session will connect again after its back-off delay.</summary>
        public bool WillReconnect;
        /// <summary>This connection had been welcomed (false: connecting or HELLO failed).</summary>
        public bool WasWelcomed;

        public override string ToString() { return Reason; }
    }
}
