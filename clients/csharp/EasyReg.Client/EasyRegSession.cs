// The connection a headset app or a display (viewer) app holds: connect, HELLO, read on one
// background thread, keep alive with PINGs, reconnect with back-off, and hand events to the
// app's thread. Every ERROR from the server is final for that connection (docs/protocol.md §1);
// auth_failed, unexpected_message and malformed also end the session: retrying cannot fix them.
using System;
using System.Collections.Generic;
using System.IO;
using System.Net.Sockets;
using System.Threading;

namespace EasyReg.Client
{
    public sealed class EasyRegSession : IDisposable
    {
        public event Action<Welcome> Welcomed;
        public event Action<PoseMessage> PoseReceived;
        public event Action<StatusMessage> StatusReceived;
        /// <summary>A server ERROR; the server closes the connection after it (Disconnected follows).</summary>
        public event Action<ErrorMessage> ErrorReceived;
        public event Action<DisconnectInfo> Disconnected;
        /// <summary>A PONG and its round trip, ms, on the host-tick clock.</summary>
        public event Action<Pong, double> PongReceived;

        readonly SessionOptions options;
        readonly object sendLock = new object();
        readonly ByteWriter sendWriter = new ByteWriter(4096);
        readonly Frame frameScratch = new Frame();
        readonly ManualResetEvent stopEvent = new ManualResetEvent(false);
        readonly object queueLock = new object();
        // A list, not a Queue: when full, the oldest POSE/STATUS/PONG is taken out from behind any
        // WELCOME/ERROR/Disconnected queued before it.
        readonly LinkedList<PendingEvent> queue = new LinkedList<PendingEvent>();

        Thread thread;
        Timer pingTimer;
        int stopRequested;                // 0/1, set once by Stop (Interlocked)
        volatile bool welcomed;
        volatile TcpClient client;        // the current connection, closed by Stop to unblock reads
        NetworkStream stream;             // under sendLock
        uint sendSequence;                // under sendLock; each side counts its own messages
        volatile string sendFailure;      // why a send closed the connection, for the Disconnected reason
        long posesReceived, statusesReceived, framesSent, pongsReceived, connectAttempts, droppedEvents;
        double lastRoundTripMs = double.NaN;
        Welcome lastWelcome;

        bool stopping { get { return Volatile.Read(ref stopRequested) != 0; } }

        public EasyRegSession(SessionOptions options)
        {
            if (options == null) throw new ArgumentNullException("options");
            if (string.IsNullOrEmpty(options.Host)) throw new ArgumentException("SessionOptions.Host is empty");
            if (options.Port < 1 || options.Port > 65535) throw new ArgumentException("SessionOptions.Port " + options.Port);
            if (options.Role == SessionRole.Viewer && (options.CameraBlock != null || options.RigCamera.HasValue))
                throw new ArgumentException("a viewer sends no camera block and no T_rig_camera");
            if (options.CameraBlock != null)
            {
                CameraKind kind;
                int w, h;
                CameraBlock.Describe(options.CameraBlock, out kind, out w, out h);   // fail here, not as a server ERROR
                // A valid ray table above ~590x590 is too big for HELLO: fail here, not on the reader thread.
                if (options.CameraBlock.Length > Protocol.MaxCameraBlock)
                    throw new ArgumentException("camera block of " + options.CameraBlock.Length + " bytes (HELLO carries at most 4 MiB)");
            }
            this.options = options;
        }

        public SessionRole Role { get { return options.Role; } }
        public SessionOptions Options { get { return options; } }
        /// <summary>Connected and welcomed: sends are accepted.</summary>
        public bool IsConnected { get { return welcomed; } }
        public Welcome LastWelcome { get { return lastWelcome; } }
        public long PosesReceived { get { return Interlocked.Read(ref posesReceived); } }
        public long StatusesReceived { get { return Interlocked.Read(ref statusesReceived); } }
        public long FramesSent { get { return Interlocked.Read(ref framesSent); } }
        public long PongsReceived { get { return Interlocked.Read(ref pongsReceived); } }
        public long ConnectAttempts { get { return Interlocked.Read(ref connectAttempts); } }
        /// <summary>Queued POSE/STATUS/PONG events dropped (the oldest first) because Poll() was not called often enough.</summary>
        public long DroppedEvents { get { return Interlocked.Read(ref droppedEvents); } }
        public double LastRoundTripMs { get { return Interlocked.CompareExchange(ref lastRoundTripMs, 0, 0); } }

        // ---- lifecycle -----------------------------------------------------------------------

        /// <summary>Connects in the background; events follow (via Poll() when DeliverOnCallerThread).</summary>
        public void Start()
        {
            if (thread != null) throw new InvalidOperationException("the session was started already (create a new one after Stop)");
            // The timer first: a handler on the reader thread may Stop() before Start returns, and
            // Stop must find the timer to dispose it.
            if (options.PingIntervalMs > 0)
                pingTimer = new Timer(delegate { if (welcomed) SendPing(); }, null, options.PingIntervalMs, options.PingIntervalMs);
            thread = new Thread(Run) { IsBackground = true, Name = "EasyReg session " + options.Host + ":" + options.Port };
            thread.Start();
        }

        /// <summary>Closes the connection, stops reconnecting and joins the reader thread.</summary>
        public void Stop()
        {
            if (Interlocked.Exchange(ref stopRequested, 1) == 0)
            {
                stopEvent.Set();
                Timer t = pingTimer;
                if (t != null) t.Dispose();
                TcpClient c = client;
                if (c != null) c.Close();
            }
            // Every call joins, not only the first: a handler on the reader thread may call Stop (that
            // thread cannot join itself), and a later Stop/Dispose from the app's thread must still wait.
            Thread r = thread;
            if (r != null && Thread.CurrentThread != r) r.Join();
        }

        public void Dispose() { Stop(); }

        /// <summary>
        /// Raises the queued events on this thread (DeliverOnCallerThread); returns how many. An
        /// exception from a handler propagates; the events after it stay queued for the next Poll.
        /// </summary>
        public int Poll(int maxEvents = int.MaxValue)
        {
            int n = 0;
            while (n < maxEvents)
            {
                PendingEvent e;
                lock (queueLock)
                {
                    if (queue.Count == 0) break;
                    e = queue.First.Value;
                    queue.RemoveFirst();
                }
                n++;
                Dispatch(e);
            }
            return n;
        }

        // ---- sending -------------------------------------------------------------------------

        /// <summary>
        /// One depth frame (headset only). False when not connected or the send failed (the
        /// connection then closes and Disconnected follows). T_world_rig is orthonormalised first.
        /// </summary>
        public bool SendFrame(ulong sequence, long hostTicks, ushort[] depth, ushort[] activeBrightness, int width, int height,
                              RigidPose? T_world_rig)
        {
            RequireHeadset("FRAME");
            RigidPose? rig = T_world_rig.HasValue ? T_world_rig.Value.Orthonormalized() : (RigidPose?)null;
            if (width < 1 || height < 1 || width > Protocol.MaxFrameSide || height > Protocol.MaxFrameSide)
                throw new ArgumentException("frame size " + width + "x" + height + " (each side 1 to 1024)");
            if (depth == null || activeBrightness == null || depth.Length != width * height || activeBrightness.Length != width * height)
                throw new ArgumentException("image arrays do not match " + width + "x" + height);
            lock (sendLock)
            {
                frameScratch.Sequence = sequence;
                frameScratch.HostTicks = hostTicks;
                frameScratch.RigPose = rig;
                frameScratch.Width = width;
                frameScratch.Height = height;
                frameScratch.Depth = depth;
                frameScratch.ActiveBrightness = activeBrightness;
                bool ok = SendLocked(frameScratch, true);
                frameScratch.Depth = frameScratch.ActiveBrightness = null;   // don't keep the caller's arrays alive
                if (ok) Interlocked.Increment(ref framesSent);
                return ok;
            }
        }

        /// <summary>Region of interest: a sphere, centre and radius in mm, in the camera or world frame.</summary>
        public bool SendRoiSphere(RegionFrame frame, double x, double y, double z, double radiusMm)
        {
            var c = new Vec3d(x, y, z);
            if (!c.IsFinite) throw new ArgumentException("ROI sphere centre is not finite");
            if (!(radiusMm > 0) || !Vec3d.IsFiniteNumber(radiusMm)) throw new ArgumentException("ROI sphere radius must be > 0");
            return Send(RoiMessage.Sphere(frame, c, radiusMm));
        }

        /// <summary>Region of interest: a box placed by T_frame_box (orthonormalised), half extents in mm.</summary>
        public bool SendRoiBox(RegionFrame frame, RigidPose T_frame_box, double halfX, double halfY, double halfZ)
        {
            var h = new Vec3d(halfX, halfY, halfZ);
            if (!h.IsFinite || !(halfX > 0 && halfY > 0 && halfZ > 0)) throw new ArgumentException("ROI box half extents must be > 0");
            return Send(RoiMessage.Box(frame, T_frame_box.Orthonormalized(), h));
        }

        /// <summary>Back to the whole scene.</summary>
        public bool ClearRoi(RegionFrame frame) { return Send(RoiMessage.Clear(frame)); }

        /// <summary>Tool-traced surface points, mm (headset only).</summary>
        public bool SendToolPoints(RegionFrame frame, IList<double[]> pointsMm)
        {
            if (pointsMm == null) throw new ArgumentNullException("pointsMm");
            return SendToolPoints(frame, ToolPoints.Flatten(pointsMm));
        }

        /// <summary>Tool-traced surface points as x, y, z triples, mm (headset only).</summary>
        public bool SendToolPoints(RegionFrame frame, double[] xyzMm)
        {
            RequireHeadset("TOOL_POINTS");
            if (xyzMm == null || xyzMm.Length % 3 != 0) throw new ArgumentException("tool points must be x, y, z triples");
            if (xyzMm.Length / 3 > Protocol.MaxToolPoints) throw new ArgumentException("at most 10000 tool points");
            foreach (double v in xyzMm) if (!Vec3d.IsFiniteNumber(v)) throw new ArgumentException("tool points must be finite");
            return Send(new ToolPoints { Frame = frame, PointsMm = (double[])xyzMm.Clone() });
        }

        public bool SendCommand(Command command)
        {
            if (command < Command.RegisterNow || command > Command.Snapshot) throw new ArgumentException("unknown command " + (uint)command);
            return Send(new CommandMessage { Command = command });
        }

        /// <summary>PING with the host-tick clock; the PONG's round trip is reported in PongReceived.</summary>
        public bool SendPing() { return Send(new Ping { ClientTicks = DisplayPosePredictor.NowHostTicks() }); }

        bool Send(Message m)
        {
            lock (sendLock) return SendLocked(m, true);
        }

        void RequireHeadset(string what)
        {
            if (options.Role != SessionRole.Headset)
                throw new InvalidOperationException("a viewer cannot send " + what + " (the server refuses it as unexpected_message)");
        }

        // Caller holds sendLock.
        bool SendLocked(Message m, bool requireWelcome)
        {
            NetworkStream s = stream;
            if (s == null || (requireWelcome && !welcomed)) return false;
            try
            {
                MessageCodec.Encode(sendWriter, m, sendSequence++);
                s.Write(sendWriter.Buffer, 0, sendWriter.Length);
                return true;
            }
            catch (Exception e) when (e is IOException || e is SocketException || e is ObjectDisposedException)
            {
                if (!stopping)
                {
                    sendFailure = "sending " + Protocol.TypeName(m.Type) + " failed: " + Describe(e, options.SendTimeoutMs, "the server is not reading");
                    TcpClient c = client;
                    if (c != null) c.Close();   // the reader thread sees it and reports Disconnected
                }
                return false;
            }
        }

        // ---- the connection thread -------------------------------------------------------------

        struct Outcome
        {
            public string Reason;
            public ErrorCode? Error;
            public bool Welcomed;
            public bool Final;   // retrying cannot help
        }

        void Run()
        {
            int delay = Math.Max(1, options.ReconnectDelayMs);
            while (!stopping)
            {
                var o = new Outcome();
                try { RunConnection(ref o); }
                catch (Exception e)
                {
                    // A bug (ours or the platform's) must not escape a background thread: that ends the
                    // app. Report it, and don't retry what would most likely fail the same way.
                    System.Diagnostics.Trace.WriteLine("EasyRegSession: the session thread failed: " + e);
                    o.Reason = stopping ? "stopped" : "the session failed: " + e.GetType().Name + ": " + e.Message;
                    o.Final = true;
                }
                bool again = options.Reconnect && !stopping && !o.Final;
                Raise(new PendingEvent
                {
                    Kind = EventKind.Disconnected,
                    Payload = new DisconnectInfo { Reason = o.Reason, Error = o.Error, WillReconnect = again, WasWelcomed = o.Welcomed },
                });
                if (!again) break;
                if (o.Welcomed) delay = Math.Max(1, options.ReconnectDelayMs);
                if (stopEvent.WaitOne(delay)) break;
                delay = Math.Min(2 * delay, Math.Max(options.MaxReconnectDelayMs, options.ReconnectDelayMs));
            }
        }

        void RunConnection(ref Outcome o)
        {
            var c = new TcpClient { NoDelay = true };
            client = c;
            Interlocked.Increment(ref connectAttempts);
            sendFailure = null;
            string where = options.Host + ":" + options.Port;
            try
            {
                if (stopping) { o.Reason = "stopped"; return; }
                IAsyncResult ar = c.BeginConnect(options.Host, options.Port, null, null);
                int which = WaitHandle.WaitAny(new[] { ar.AsyncWaitHandle, stopEvent }, options.ConnectTimeoutMs);
                if (which == 1) { o.Reason = "stopped"; return; }
                if (which == WaitHandle.WaitTimeout) { o.Reason = "connecting to " + where + " timed out after " + options.ConnectTimeoutMs + " ms"; return; }
                c.EndConnect(ar);
                c.SendTimeout = options.SendTimeoutMs;
                c.ReceiveTimeout = options.ConnectTimeoutMs;   // until WELCOME
                lock (sendLock)
                {
                    stream = c.GetStream();
                    sendSequence = 0;
                    var hello = new Hello
                    {
                        Token = options.Token ?? "",
                        Device = options.Device ?? "",
                        App = options.App ?? "",
                        Viewer = options.Role == SessionRole.Viewer,
                        CameraBlock = options.CameraBlock,
                        RigCamera = options.RigCamera.HasValue ? options.RigCamera.Value.Orthonormalized() : (RigidPose?)null,
                    };
                    if (!SendLocked(hello, false)) { o.Reason = sendFailure ?? "sending HELLO failed"; return; }
                }
                ReadLoop(c, ref o);
            }
            catch (Exception e) when (e is IOException || e is SocketException || e is ObjectDisposedException || e is InvalidOperationException)
            {
                if (stopping) o.Reason = "stopped";
                else if (sendFailure != null) o.Reason = sendFailure;
                else if (!o.Welcomed && IsTimeout(e)) o.Reason = "no WELCOME from " + where + " within " + options.ConnectTimeoutMs + " ms";
                else if (IsTimeout(e)) o.Reason = "the server sent nothing for " + options.ServerSilenceTimeoutMs + " ms";
                else o.Reason = (o.Welcomed ? "connection to " : "connecting to ") + where + " failed: " + Describe(e, 0, null);
            }
            finally
            {
                welcomed = false;
                lock (sendLock) stream = null;
                client = null;
                c.Close();
            }
        }

        void ReadLoop(TcpClient c, ref Outcome o)
        {
            NetworkStream s = c.GetStream();
            var decoder = new StreamDecoder();
            var buffer = new byte[64 * 1024];
            while (true)
            {
                int n = s.Read(buffer, 0, buffer.Length);
                if (n <= 0)
                {
                    o.Reason = stopping ? "stopped" : sendFailure ?? (o.Welcomed ? "the server closed the connection" : "the server closed the connection before WELCOME");
                    return;
                }
                decoder.Feed(buffer, 0, n);
                try
                {
                    DecodedMessage m;
                    while (decoder.TryNext(out m))
                        if (!Handle(c, m, ref o)) return;
                }
                catch (ProtocolException e)
                {
                    o.Reason = "the server's stream is not valid EasyREG (" + ErrorCodes.Name(e.Code) + "): " + e.Message;
                    return;
                }
            }
        }

        // False ends the connection (o says why).
        bool Handle(TcpClient c, DecodedMessage d, ref Outcome o)
        {
            if (!Protocol.IsServerToClient(d.Type))
            {
                o.Reason = "the server sent " + Protocol.TypeName(d.Type) + ", which only clients send";
                return false;
            }
            if (d.Type == MessageType.Error)
            {
                var e = (ErrorMessage)d.Message;
                o.Error = e.Code;
                o.Reason = "server ERROR " + e.CodeName + ": " + e.Text;
                o.Final = IsFinal(e.Code);
                Raise(new PendingEvent { Kind = EventKind.Error, Payload = e });
                return false;   // every server ERROR is final for the connection; the server closes
            }
            if (!o.Welcomed)
            {
                if (d.Type != MessageType.Welcome)
                {
                    o.Reason = "the server sent " + Protocol.TypeName(d.Type) + " before WELCOME";
                    return false;
                }
                var w = (Welcome)d.Message;
                if (options.Role == SessionRole.Viewer && !w.IsViewer)
                {
                    o.Reason = "the server welcomed this viewer as a headset: it does not support viewers";
                    o.Final = true;
                    return false;
                }
                o.Welcomed = true;
                lastWelcome = w;
                c.ReceiveTimeout = options.ServerSilenceTimeoutMs > 0 ? options.ServerSilenceTimeoutMs : 0;
                welcomed = true;
                Raise(new PendingEvent { Kind = EventKind.Welcomed, Payload = w });
                return true;
            }
            switch (d.Type)
            {
                case MessageType.Welcome:
                    o.Reason = "the server sent a second WELCOME";
                    return false;
                case MessageType.Pose:
                    Interlocked.Increment(ref posesReceived);
                    Raise(new PendingEvent { Kind = EventKind.Pose, Payload = d.Message });
                    return true;
                case MessageType.Status:
                    Interlocked.Increment(ref statusesReceived);
                    Raise(new PendingEvent { Kind = EventKind.Status, Payload = d.Message });
                    return true;
                case MessageType.Pong:
                {
                    var p = (Pong)d.Message;
                    double rtt = (DisplayPosePredictor.NowHostTicks() - p.ClientTicks) / 1e4;
                    Interlocked.Exchange(ref lastRoundTripMs, rtt);
                    Interlocked.Increment(ref pongsReceived);
                    Raise(new PendingEvent { Kind = EventKind.Pong, Payload = p, RoundTripMs = rtt });
                    return true;
                }
            }
            return true;
        }

        // ---- event delivery ------------------------------------------------------------------

        enum EventKind { Welcomed, Pose, Status, Error, Disconnected, Pong }

        struct PendingEvent
        {
            public EventKind Kind;
            public object Payload;
            public double RoundTripMs;
        }

        void Raise(PendingEvent e)
        {
            if (options.DeliverOnCallerThread)
            {
                lock (queueLock)
                {
                    if (IsDroppable(e.Kind) && queue.Count >= Math.Max(1, options.MaxQueuedEvents))
                    {
                        // Drop the oldest, not the newest: an app that stalled catches up on fresh poses.
                        Interlocked.Increment(ref droppedEvents);
                        LinkedListNode<PendingEvent> n = queue.First;
                        while (n != null && !IsDroppable(n.Value.Kind)) n = n.Next;
                        if (n == null) return;   // only WELCOME/ERROR/Disconnected queued: drop this one
                        queue.Remove(n);
                    }
                    queue.AddLast(e);
                }
                return;
            }
            try { Dispatch(e); }
            catch (Exception ex)
            {
                // A handler's bug must not kill the reader thread (and with it the connection).
                System.Diagnostics.Trace.WriteLine("EasyRegSession: event handler threw: " + ex);
            }
        }

        // Handlers are read at delivery time, so subscribing after Start() but before Poll() works.
        void Dispatch(PendingEvent e)
        {
            switch (e.Kind)
            {
                case EventKind.Welcomed: { var h = Welcomed; if (h != null) h((Welcome)e.Payload); break; }
                case EventKind.Pose: { var h = PoseReceived; if (h != null) h((PoseMessage)e.Payload); break; }
                case EventKind.Status: { var h = StatusReceived; if (h != null) h((StatusMessage)e.Payload); break; }
                case EventKind.Error: { var h = ErrorReceived; if (h != null) h((ErrorMessage)e.Payload); break; }
                case EventKind.Disconnected: { var h = Disconnected; if (h != null) h((DisconnectInfo)e.Payload); break; }
                case EventKind.Pong: { var h = PongReceived; if (h != null) h((Pong)e.Payload, e.RoundTripMs); break; }
            }
        }

        // ---- helpers -------------------------------------------------------------------------

        static bool IsDroppable(EventKind k) { return k == EventKind.Pose || k == EventKind.Status || k == EventKind.Pong; }

        /// <summary>
        /// ERRORs that retrying cannot fix: a wrong token, and a client/server mismatch (this client
        /// sends what that server refuses, e.g. a headset HELLO to a viewers-only server), and a
        /// camera table the server cannot use (the same table would be refused again).
        /// </summary>
        static bool IsFinal(ErrorCode code)
        {
            return code == ErrorCode.AuthFailed || code == ErrorCode.UnexpectedMessage || code == ErrorCode.Malformed ||
                   code == ErrorCode.BadCamera;
        }

        static bool IsTimeout(Exception e)
        {
            for (Exception x = e; x != null; x = x.InnerException)
            {
                var se = x as SocketException;
                if (se != null && (se.SocketErrorCode == SocketError.TimedOut || se.SocketErrorCode == SocketError.WouldBlock))
                    return true;
            }
            return false;
        }

        static string Describe(Exception e, int timeoutMs, string timeoutMeaning)
        {
            if (timeoutMs > 0 && IsTimeout(e)) return "timed out after " + timeoutMs + " ms (" + timeoutMeaning + ")";
            Exception inner = e;
            while (inner.InnerException != null) inner = inner.InnerException;
            return inner.Message;
        }
    }
}
