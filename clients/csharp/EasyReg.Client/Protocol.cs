// EasyREG wire protocol v1 constants and enums (docs/protocol.md sections 1 and 4).
using System;

namespace EasyReg.Client
{
    public static class Protocol
    {
        public const ushort Version = 1;
        public const int HeaderBytes = 16;
        public const int MaxText = 1024;             // bytes of UTF-8 in any string field
        public const int MaxFrameSide = 1024;        // FRAME width/height cap (AHAT is 512)
        public const int MaxCameraBlock = 4 * 1024 * 1024;
        public const int MaxToolPoints = 10000;
        public const int MaxStatusJson = 64 * 1024;
        public const int PoseBytes = 96;             // 12 x f64, rows 0-2 of the 4x4 matrix
        public const int PosePayloadBytes = 256;     // what the server sends (the cap is 260)

        // HELLO flags
        public const byte HelloHasCamera = 1 << 0;
        public const byte HelloHasRigCamera = 1 << 1;
        public const byte HelloViewer = 1 << 2;
        // WELCOME flags
        public const ushort WelcomeViewer = 1 << 0;
        // FRAME flags
        public const byte FrameHasRigPose = 1 << 0;

        internal static readonly byte[] Magic = { (byte)'E', (byte)'Z', (byte)'R', (byte)'G' };

        public static bool IsKnownType(ushort type)
        {
            return (type >= 0x01 && type <= 0x06) || (type >= 0x41 && type <= 0x45);
        }

        /// <summary>Largest payload accepted for a type; a header promising more is too_large.</summary>
        public static uint MaxPayload(MessageType type)
        {
            switch (type)
            {
                case MessageType.Hello: return 3 * (2 + MaxText) + 1 + 4 + MaxCameraBlock + 96;   // 4,197,483
                case MessageType.Frame: return 120 + 4u * MaxFrameSide * MaxFrameSide;            // 4,194,424
                case MessageType.Roi: return 4 + 96 + 24;                                           // 124
                case MessageType.ToolPoints: return 8 + 24 * MaxToolPoints;                         // 240,008
                case MessageType.Command: return 4;
                case MessageType.Ping: return 8;
                case MessageType.Welcome: return 4 + 2 * (2 + MaxText) + 4;                         // 2,060
                case MessageType.Error: return 2 + 2 + MaxText;                                     // 1,028
                case MessageType.Pose: return 24 + 4 + 192 + 16 + 24;                               // 260
                case MessageType.Status: return 4 + MaxStatusJson;                                  // 65,540
                case MessageType.Pong: return 16;
            }
            return 0;
        }

        public static string TypeName(MessageType type)
        {
            switch (type)
            {
                case MessageType.Hello: return "HELLO";
                case MessageType.Frame: return "FRAME";
                case MessageType.Roi: return "ROI";
                case MessageType.ToolPoints: return "TOOL_POINTS";
                case MessageType.Command: return "COMMAND";
                case MessageType.Ping: return "PING";
                case MessageType.Welcome: return "WELCOME";
                case MessageType.Error: return "ERROR";
                case MessageType.Pose: return "POSE";
                case MessageType.Status: return "STATUS";
                case MessageType.Pong: return "PONG";
            }
            return "type_" + (ushort)type;
        }

        /// <summary>True for the types the server sends (WELCOME, ERROR, POSE, STATUS, PONG).</summary>
        public static bool IsServerToClient(MessageType type)
        {
            return (ushort)type >= 0x41 && (ushort)type <= 0x45;
        }
    }

    public enum MessageType : ushort
    {
        Hello = 0x01, Frame = 0x02, Roi = 0x03, ToolPoints = 0x04, Command = 0x05, Ping = 0x06,
        Welcome = 0x41, Error = 0x42, Pose = 0x43, Status = 0x44, Pong = 0x45,
    }

    /// <summary>ERROR codes. Servers may send codes this list does not know: keep the number.</summary>
    public enum ErrorCode : ushort
    {
        BadMagic = 1, UnsupportedVersion = 2, TooLarge = 3, Malformed = 4, UnknownType = 5,
        AuthFailed = 6, Busy = 7, Timeout = 8, UnexpectedMessage = 9, NoCamera = 10, BadFrame = 11,
        Internal = 12, ShuttingDown = 13, BadCamera = 14, Superseded = 15,
    }

    public static class ErrorCodes
    {
        static readonly string[] names =
        {
            null, "bad_magic", "unsupported_version", "too_large", "malformed", "unknown_type", "auth_failed",
            "busy", "timeout", "unexpected_message", "no_camera", "bad_frame", "internal", "shutting_down",
            "bad_camera", "superseded",
        };

        /// <summary>The server's snake_case name; "code_N" for a code this build does not know.</summary>
        public static string Name(ErrorCode code)
        {
            int n = (int)code;
            return n > 0 && n < names.Length ? names[n] : "code_" + n;
        }

        public static bool TryParse(string name, out ErrorCode code)
        {
            for (int i = 1; i < names.Length; i++)
                if (names[i] == name) { code = (ErrorCode)i; return true; }
            code = 0;
            return false;
        }
    }

    public enum TrackingState : byte { Searching = 0, Tracking = 1, Lost = 2 }

    /// <summary>Why a POSE is not TRACKING. Servers may add reasons: keep the number.</summary>
    public enum PoseReason : byte
    {
        None = 0, Registering = 1, RegistrationFailed = 2, TooFewPoints = 3, HighRmse = 4, PoseJump = 5,
        Paused = 6, NoCamera = 7, FewInliers = 8, IllConditioned = 9, LowSupport = 10,
    }

    public static class PoseReasons
    {
        static readonly string[] names =
        {
            "none", "registering", "registration_failed", "too_few_points", "high_rmse", "pose_jump", "paused",
            "no_camera", "few_inliers", "ill_conditioned", "low_support",
        };

        public static string Name(PoseReason reason)
        {
            int n = (int)reason;
            return n < names.Length ? names[n] : "reason_" + n;
        }
    }

    public static class TrackingStates
    {
        public static string Name(TrackingState state)
        {
            switch (state)
            {
                case TrackingState.Searching: return "SEARCHING";
                case TrackingState.Tracking: return "TRACKING";
                case TrackingState.Lost: return "LOST";
            }
            return "state_" + (int)state;
        }
    }

    [Flags]
    public enum PoseFlags : ushort
    {
        None = 0, PoseValid = 1, WorldPose = 2, CatchUp = 4, VelocityValid = 8, Registered = 16,
    }

    /// <summary>Snapshot asks the server's picture outputs for the newest frame; it changes nothing.</summary>
    public enum Command : uint { RegisterNow = 1, Reset = 2, Pause = 3, Resume = 4, Snapshot = 5 }

    public static class Commands
    {
        /// <summary>The names the server uses in STATUS and events files.</summary>
        public static string Name(Command command)
        {
            switch (command)
            {
                case Command.RegisterNow: return "register";
                case Command.Reset: return "reset";
                case Command.Pause: return "pause";
                case Command.Resume: return "resume";
                case Command.Snapshot: return "snapshot";
            }
            return "command_" + (uint)command;
        }

        public static bool TryParse(string name, out Command command)
        {
            switch (name)
            {
                case "register": case "register_now": command = Command.RegisterNow; return true;
                case "reset": command = Command.Reset; return true;
                case "pause": command = Command.Pause; return true;
                case "resume": command = Command.Resume; return true;
                case "snapshot": command = Command.Snapshot; return true;
            }
            command = 0;
            return false;
        }
    }

    /// <summary>The frame an ROI or tool points are expressed in.</summary>
    public enum RegionFrame : byte { Camera = 0, World = 1 }

    public enum RoiShape : byte { Clear = 0, Sphere = 1, Box = 2 }

    /// <summary>A protocol violation, with the code the server would answer it with.</summary>
    public class ProtocolException : Exception
    {
        public ErrorCode Code { get; private set; }

        public ProtocolException(ErrorCode code, string message) : base(message) { Code = code; }
    }
}
