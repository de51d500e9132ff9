// One class per protocol message (docs/protocol.md section 3). Plain data: the codec
// (MessageCodec) validates and converts; these only hold fields and convenience getters.
using System;
using System.Collections.Generic;

namespace EasyReg.Client
{
    public abstract class Message
    {
        public abstract MessageType Type { get; }
    }

    /// <summary>A decoded message with its header's sequence (the sender's counter, for logs).</summary>
    public struct DecodedMessage
    {
        public MessageType Type;
        public uint Sequence;
        public Message Message;
    }

    // ---- headset/viewer -> server ----------------------------------------------------------

    public sealed class Hello : Message
    {
        public override MessageType Type { get { return MessageType.Hello; } }
        public string Token = "";
        public string Device = "";
        public string App = "";
        /// <summary>HELLO flags bit 2: a display that only receives POSE/STATUS; no camera block, no rig pose.</summary>
        public bool Viewer;
        /// <summary>Camera block (recording.md "Camera block"), or null to use the server's camera.</summary>
        public byte[] CameraBlock;
        /// <summary>T_rig_camera, mm: AHAT camera points into the rig frame; null means identity.</summary>
        public RigidPose? RigCamera;
    }

    public sealed class Frame : Message
    {
        public override MessageType Type { get { return MessageType.Frame; } }
        public ulong Sequence;
        /// <summary>Capture time, 100 ns ticks (Research Mode HostTicks).</summary>
        public long HostTicks;
        /// <summary>T_world_rig, mm, or null when the frame has no head pose (identity goes on the wire).</summary>
        public RigidPose? RigPose;
        public int Width;
        public int Height;
        /// <summary>Depth along each pixel's ray, mm, row-major (v·Width + u).</summary>
        public ushort[] Depth;
        public ushort[] ActiveBrightness;
    }

    public sealed class RoiMessage : Message
    {
        public override MessageType Type { get { return MessageType.Roi; } }
        public RoiShape Shape;
        public RegionFrame Frame;
        /// <summary>Sphere centre, mm.</summary>
        public Vec3d CenterMm;
        public double RadiusMm;
        /// <summary>T_frame_box: places the box (centred at its origin) in Frame, mm.</summary>
        public RigidPose BoxPose = RigidPose.Identity;
        public Vec3d HalfExtentsMm;

        public static RoiMessage Clear(RegionFrame frame) { return new RoiMessage { Shape = RoiShape.Clear, Frame = frame }; }

        public static RoiMessage Sphere(RegionFrame frame, Vec3d centerMm, double radiusMm)
        {
            return new RoiMessage { Shape = RoiShape.Sphere, Frame = frame, CenterMm = centerMm, RadiusMm = radiusMm };
        }

        public static RoiMessage Box(RegionFrame frame, RigidPose T_frame_box, Vec3d halfExtentsMm)
        {
            return new RoiMessage { Shape = RoiShape.Box, Frame = frame, BoxPose = T_frame_box, HalfExtentsMm = halfExtentsMm };
        }
    }

    public sealed class ToolPoints : Message
    {
        public override MessageType Type { get { return MessageType.ToolPoints; } }
        public RegionFrame Frame;
        /// <summary>Points as x, y, z triples, mm (length 3·Count).</summary>
        public double[] PointsMm = new double[0];

        public int Count { get { return PointsMm.Length / 3; } }
        public Vec3d this[int i] { get { return new Vec3d(PointsMm[3 * i], PointsMm[3 * i + 1], PointsMm[3 * i + 2]); } }

        public static double[] Flatten(IList<double[]> points)
        {
            var xyz = new double[3 * points.Count];
            for (int i = 0; i < points.Count; i++)
            {
                double[] p = points[i];
                if (p == null || p.Length != 3) throw new ArgumentException("tool point " + i + " is not 3 numbers");
                xyz[3 * i] = p[0]; xyz[3 * i + 1] = p[1]; xyz[3 * i + 2] = p[2];
            }
            return xyz;
        }
    }

    public sealed class CommandMessage : Message
    {
        public override MessageType Type { get { return MessageType.Command; } }
        public Command Command;
    }

    public sealed class Ping : Message
    {
        public override MessageType Type { get { return MessageType.Ping; } }
        /// <summary>Echoed in PONG; the session sends its host-tick clock (100 ns).</summary>
        public long ClientTicks;
    }

    // ---- server -> headset/viewer ----------------------------------------------------------

    public sealed class Welcome : Message
    {
        public override MessageType Type { get { return MessageType.Welcome; } }
        public ushort Version = Protocol.Version;
        /// <summary>Bit 0: connected as a viewer. Servers before the viewer extension write 0.</summary>
        public ushort Flags;
        /// <summary>"easyreg &lt;version&gt;".</summary>
        public string ServerName = "";
        /// <summary>The model file's name.</summary>
        public string Model = "";
        public uint ModelPoints;

        public bool IsViewer { get { return (Flags & Protocol.WelcomeViewer) != 0; } }
    }

    public sealed class ErrorMessage : Message
    {
        public override MessageType Type { get { return MessageType.Error; } }
        public ErrorCode Code;
        public string Text = "";

        public string CodeName { get { return ErrorCodes.Name(Code); } }
        public override string ToString() { return CodeName + ": " + Text; }
    }

    public sealed class PoseMessage : Message
    {
        public override MessageType Type { get { return MessageType.Pose; } }
        public ulong FrameSequence;
        /// <summary>The answered frame's host ticks (100 ns), echoed.</summary>
        public long HostTicks;
        public TrackingState State;
        public PoseReason Reason;
        public PoseFlags Flags;
        /// <summary>T_camera_model, mm. Meaningful only when PoseValid.</summary>
        public RigidPose CameraModel = RigidPose.Identity;
        /// <summary>T_world_model, mm. Meaningful only when PoseValid and WorldPose.</summary>
        public RigidPose WorldModel = RigidPose.Identity;
        public float RmseMm;
        public float InlierFraction;
        public float LatencyMs;
        public uint ScenePoints;
        /// <summary>d/dt of the reference pose's translation, mm/s, in its reference frame (world when WorldPose).</summary>
        public Vec3d LinearVelocityMmS;
        /// <summary>Rotation-vector rate, deg/s, in the reference frame.</summary>
        public Vec3d AngularVelocityDegS;

        public bool PoseValid { get { return (Flags & PoseFlags.PoseValid) != 0; } }
        public bool WorldPose { get { return (Flags & PoseFlags.WorldPose) != 0; } }
        public bool CatchUp { get { return (Flags & PoseFlags.CatchUp) != 0; } }
        public bool VelocityValid { get { return (Flags & PoseFlags.VelocityValid) != 0; } }
        public bool Registered { get { return (Flags & PoseFlags.Registered) != 0; } }
        public bool IsTracking { get { return State == TrackingState.Tracking && PoseValid; } }
        /// <summary>T_world_model when valid and world-referenced, else T_camera_model when valid, else null.</summary>
        public RigidPose? BestPose { get { return !PoseValid ? (RigidPose?)null : WorldPose ? WorldModel : CameraModel; } }
        public string ReasonName { get { return PoseReasons.Name(Reason); } }
    }

    public sealed class StatusMessage : Message
    {
        public override MessageType Type { get { return MessageType.Status; } }
        /// <summary>The raw JSON object (docs/protocol.md section 8).</summary>
        public string Json = "{}";

        Dictionary<string, object> fields;
        string parseError;

        /// <summary>The parsed object; empty (and ParseError set) if the JSON is not an object.</summary>
        public Dictionary<string, object> Fields
        {
            get
            {
                if (fields == null)
                {
                    try
                    {
                        fields = MiniJson.Parse(Json) as Dictionary<string, object>;
                        if (fields == null) parseError = "STATUS is not a JSON object";
                    }
                    catch (FormatException e) { parseError = e.Message; }
                    if (fields == null) fields = new Dictionary<string, object>();
                }
                return fields;
            }
        }

        public string ParseError { get { var unused = Fields; return parseError; } }

        /// <summary>"SEARCHING", "TRACKING", "LOST", or null.</summary>
        public string State { get { return GetString("state"); } }
        /// <summary>"status" for the 1 Hz report, else why it was sent (roi_set, command, registered, state, error…).</summary>
        public string Event { get { return GetString("event"); } }
        public string Message { get { return GetString("message"); } }

        public string GetString(string key)
        {
            object v;
            return Fields.TryGetValue(key, out v) ? v as string : null;
        }

        public double? GetNumber(string key)
        {
            object v;
            return Fields.TryGetValue(key, out v) && v is double ? (double?)(double)v : null;
        }
    }

    public sealed class Pong : Message
    {
        public override MessageType Type { get { return MessageType.Pong; } }
        public long ClientTicks;
        /// <summary>The server's steady clock, 100 ns, arbitrary epoch.</summary>
        public long ServerTicks;
    }
}
