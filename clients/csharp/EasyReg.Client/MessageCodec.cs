// Encoding and decoding of whole messages (header + payload), with the same checks as the
// server's decoder (src/net/protocol.cpp), so a client refuses what the server would refuse
// and a malformed server stream is caught at the message that broke it.
using System;
using System.Text;

namespace EasyReg.Client
{
    public static class MessageCodec
    {
        // ---- encoding ----------------------------------------------------------------------

        /// <summary>Header + payload. Poses are written as given (the session orthonormalises).</summary>
        public static byte[] Encode(Message message, uint sequence)
        {
            var w = new ByteWriter(64);
            Encode(w, message, sequence);
            return w.ToArray();
        }

        /// <summary>Encodes into a reusable buffer (grown when needed); returns the byte count.</summary>
        public static int Encode(Message message, uint sequence, ref byte[] buffer)
        {
            var w = new ByteWriter(16) { Buffer = buffer ?? new byte[256] };
            Encode(w, message, sequence);
            buffer = w.Buffer;
            return w.Length;
        }

        internal static void Encode(ByteWriter w, Message message, uint sequence)
        {
            if (message == null) throw new ArgumentNullException("message");
            w.Reset();
            w.Bytes(Protocol.Magic, 0, 4);
            w.U16(Protocol.Version);
            w.U16((ushort)message.Type);
            w.U32(0);  // payload length, patched below
            w.U32(sequence);
            WritePayload(w, message);
            w.PatchU32(8, (uint)(w.Length - Protocol.HeaderBytes));
        }

        static void WritePayload(ByteWriter w, Message message)
        {
            switch (message.Type)
            {
                case MessageType.Hello: WriteHello(w, (Hello)message); return;
                case MessageType.Frame: WriteFrame(w, (Frame)message); return;
                case MessageType.Roi: WriteRoi(w, (RoiMessage)message); return;
                case MessageType.ToolPoints: WriteToolPoints(w, (ToolPoints)message); return;
                case MessageType.Command: w.U32((uint)((CommandMessage)message).Command); return;
                case MessageType.Ping: w.I64(((Ping)message).ClientTicks); return;
                case MessageType.Welcome:
                {
                    var m = (Welcome)message;
                    w.U16(m.Version);
                    w.U16(m.Flags);
                    w.String(m.ServerName);
                    w.String(m.Model);
                    w.U32(m.ModelPoints);
                    return;
                }
                case MessageType.Error:
                {
                    var m = (ErrorMessage)message;
                    w.U16((ushort)m.Code);
                    w.String(m.Text);
                    return;
                }
                case MessageType.Pose: WritePose(w, (PoseMessage)message); return;
                case MessageType.Status:
                {
                    byte[] json = Encoding.UTF8.GetBytes(((StatusMessage)message).Json ?? "");
                    if (json.Length > Protocol.MaxStatusJson) throw new ArgumentException("STATUS JSON of " + json.Length + " bytes (at most 65536)");
                    w.U32((uint)json.Length);
                    w.Bytes(json, 0, json.Length);
                    return;
                }
                case MessageType.Pong:
                {
                    var m = (Pong)message;
                    w.I64(m.ClientTicks);
                    w.I64(m.ServerTicks);
                    return;
                }
            }
            throw new ArgumentException("cannot encode message type " + (ushort)message.Type);
        }

        static void WriteHello(ByteWriter w, Hello m)
        {
            if (m.Viewer && (m.CameraBlock != null || m.RigCamera.HasValue))
                throw new ArgumentException("a viewer HELLO carries no camera block and no T_rig_camera");
            if (m.CameraBlock != null && m.CameraBlock.Length > Protocol.MaxCameraBlock)
                throw new ArgumentException("camera block of " + m.CameraBlock.Length + " bytes (at most 4 MiB)");
            w.String(m.Token);
            w.String(m.Device);
            w.String(m.App);
            byte flags = (byte)((m.CameraBlock != null ? Protocol.HelloHasCamera : 0) |
                                (m.RigCamera.HasValue ? Protocol.HelloHasRigCamera : 0) |
                                (m.Viewer ? Protocol.HelloViewer : 0));
            w.U8(flags);
            if (m.CameraBlock != null)
            {
                w.U32((uint)m.CameraBlock.Length);
                w.Bytes(m.CameraBlock, 0, m.CameraBlock.Length);
            }
            if (m.RigCamera.HasValue) w.Pose(m.RigCamera.Value);
        }

        static void WriteFrame(ByteWriter w, Frame f)
        {
            if (f.Width < 1 || f.Height < 1 || f.Width > Protocol.MaxFrameSide || f.Height > Protocol.MaxFrameSide)
                throw new ArgumentException("FRAME size " + f.Width + "x" + f.Height + " (each side 1 to 1024)");
            int n = f.Width * f.Height;
            if (f.Depth == null || f.ActiveBrightness == null || f.Depth.Length != n || f.ActiveBrightness.Length != n)
                throw new ArgumentException("FRAME image arrays do not match " + f.Width + "x" + f.Height);
            w.Ensure(120 + 4 * n);
            w.U64(f.Sequence);
            w.I64(f.HostTicks);
            w.U8(f.RigPose.HasValue ? Protocol.FrameHasRigPose : (byte)0);
            w.Zeros(3);
            w.U16((ushort)f.Width);
            w.U16((ushort)f.Height);
            w.Pose(f.RigPose ?? RigidPose.Identity);   // always present: identity must pass the rigidity check
            w.U16Array(f.Depth, n);
            w.U16Array(f.ActiveBrightness, n);
        }

        static void WriteRoi(ByteWriter w, RoiMessage m)
        {
            if (m.Shape > RoiShape.Box) throw new ArgumentException("ROI shape " + (int)m.Shape);
            if (m.Frame > RegionFrame.World) throw new ArgumentException("ROI frame " + (int)m.Frame);
            w.U8((byte)m.Shape);
            w.U8((byte)m.Frame);
            w.U16(0);
            if (m.Shape == RoiShape.Sphere)
            {
                w.Vec3(m.CenterMm);
                w.F64(m.RadiusMm);
            }
            else if (m.Shape == RoiShape.Box)
            {
                w.Pose(m.BoxPose);
                w.Vec3(m.HalfExtentsMm);
            }
        }

        static void WriteToolPoints(ByteWriter w, ToolPoints m)
        {
            double[] p = m.PointsMm ?? new double[0];
            if (p.Length % 3 != 0) throw new ArgumentException("TOOL_POINTS: the coordinates are not x, y, z triples");
            if (p.Length / 3 > Protocol.MaxToolPoints) throw new ArgumentException("TOOL_POINTS: " + p.Length / 3 + " points (at most 10000)");
            if (m.Frame > RegionFrame.World) throw new ArgumentException("TOOL_POINTS frame " + (int)m.Frame);
            w.U8((byte)m.Frame);
            w.Zeros(3);
            w.U32((uint)(p.Length / 3));
            foreach (double v in p) w.F64(v);
        }

        static void WritePose(ByteWriter w, PoseMessage m)
        {
            w.U64(m.FrameSequence);
            w.I64(m.HostTicks);
            w.U8((byte)m.State);
            w.U8((byte)m.Reason);
            w.U16((ushort)m.Flags);
            w.U32(0);
            w.Pose(m.CameraModel);
            w.Pose(m.WorldModel);
            w.F32(m.RmseMm);
            w.F32(m.InlierFraction);
            w.F32(m.LatencyMs);
            w.U32(m.ScenePoints);
            w.Vec3f(m.LinearVelocityMmS);
            w.Vec3f(m.AngularVelocityDegS);
        }

        // ---- decoding ----------------------------------------------------------------------

        public struct Header
        {
            public MessageType Type;
            public uint PayloadBytes;
            public uint Sequence;
        }

        /// <summary>
        /// Checks a 16-byte header in the server's order — magic, version, type, then the type's
        /// cap — so nothing is allocated for a payload that would be refused.
        /// </summary>
        public static Header DecodeHeader(byte[] data, int offset)
        {
            if (data == null || data.Length - offset < Protocol.HeaderBytes) throw new ArgumentException("a header is 16 bytes");
            for (int i = 0; i < 4; i++)
                if (data[offset + i] != Protocol.Magic[i])
                    throw new ProtocolException(ErrorCode.BadMagic, "bad magic: this is not an EasyREG protocol stream (expected \"EZRG\")");
            var r = new ByteReader(data, offset + 4, 12, "header");
            ushort version = r.U16("version");
            ushort type = r.U16("type");
            uint length = r.U32("length");
            uint sequence = r.U32("sequence");
            if (version != Protocol.Version)
                throw new ProtocolException(ErrorCode.UnsupportedVersion, "protocol version " + version + " (this client speaks 1)");
            if (!Protocol.IsKnownType(type)) throw new ProtocolException(ErrorCode.UnknownType, "unknown message type " + type);
            var t = (MessageType)type;
            uint cap = Protocol.MaxPayload(t);
            if (length > cap)
                throw new ProtocolException(ErrorCode.TooLarge, Protocol.TypeName(t) + " payload of " + length + " bytes exceeds its cap of " + cap);
            return new Header { Type = t, PayloadBytes = length, Sequence = sequence };
        }

        public static Message Decode(MessageType type, byte[] payload)
        {
            return Decode(type, payload, 0, payload == null ? 0 : payload.Length);
        }

        /// <summary>A payload of exactly count bytes; any violation is a ProtocolException (Malformed, naming the field).</summary>
        public static Message Decode(MessageType type, byte[] payload, int offset, int count)
        {
            if (!Protocol.IsKnownType((ushort)type)) throw new ProtocolException(ErrorCode.UnknownType, "unknown message type " + (ushort)type);
            if ((uint)count > Protocol.MaxPayload(type))
                throw new ProtocolException(ErrorCode.TooLarge, Protocol.TypeName(type) + " payload of " + count + " bytes exceeds its cap");
            string name = Protocol.TypeName(type);
            var r = new ByteReader(payload ?? new byte[0], offset, count, name);
            Message m = ReadPayload(type, r);
            if (r.Remaining != 0) throw new ProtocolException(ErrorCode.Malformed, name + " has " + r.Remaining + " trailing bytes");
            return m;
        }

        static Message ReadPayload(MessageType type, ByteReader r)
        {
            switch (type)
            {
                case MessageType.Hello: return ReadHello(r);
                case MessageType.Frame: return ReadFrame(r);
                case MessageType.Roi: return ReadRoi(r);
                case MessageType.ToolPoints: return ReadToolPoints(r);
                case MessageType.Command:
                {
                    uint c = r.U32("COMMAND code");
                    if (c < 1 || c > 5) Malformed("COMMAND code " + c + " (1 register, 2 reset, 3 pause, 4 resume, 5 snapshot)");
                    return new CommandMessage { Command = (Command)c };
                }
                case MessageType.Ping: return new Ping { ClientTicks = r.I64("PING ticks") };
                case MessageType.Welcome:
                {
                    var m = new Welcome();
                    m.Version = r.U16("WELCOME version");
                    if (m.Version != Protocol.Version)
                        throw new ProtocolException(ErrorCode.UnsupportedVersion, "WELCOME: server speaks version " + m.Version);
                    m.Flags = r.U16("WELCOME flags");
                    m.ServerName = r.String("WELCOME server");
                    m.Model = r.String("WELCOME model");
                    m.ModelPoints = r.U32("WELCOME model points");
                    return m;
                }
                case MessageType.Error:
                {
                    var m = new ErrorMessage();
                    m.Code = (ErrorCode)r.U16("ERROR code");   // unknown codes kept as numbers
                    m.Text = r.String("ERROR text");
                    return m;
                }
                case MessageType.Pose: return ReadPose(r);
                case MessageType.Status:
                {
                    uint n = r.U32("STATUS length");
                    if (n != r.Remaining) Malformed("STATUS length does not match the message size");
                    byte[] json = r.Bytes((int)n, "STATUS text");
                    return new StatusMessage { Json = Encoding.UTF8.GetString(json) };
                }
                case MessageType.Pong:
                {
                    var m = new Pong();
                    m.ClientTicks = r.I64("PONG client ticks");
                    m.ServerTicks = r.I64("PONG server ticks");
                    return m;
                }
            }
            throw new ProtocolException(ErrorCode.UnknownType, "unknown message type " + (ushort)type);
        }

        static Hello ReadHello(ByteReader r)
        {
            var m = new Hello();
            m.Token = r.String("HELLO token");
            m.Device = r.String("HELLO device");
            m.App = r.String("HELLO app");
            byte flags = r.U8("HELLO flags");
            if ((flags & ~(Protocol.HelloHasCamera | Protocol.HelloHasRigCamera | Protocol.HelloViewer)) != 0)
                Malformed("HELLO flags has unknown bits");
            m.Viewer = (flags & Protocol.HelloViewer) != 0;
            if (m.Viewer && (flags & (Protocol.HelloHasCamera | Protocol.HelloHasRigCamera)) != 0)
                Malformed("HELLO flags: a viewer sends no camera block and no T_rig_camera");
            if ((flags & Protocol.HelloHasCamera) != 0)
            {
                uint n = r.U32("HELLO camera block length");
                if (n > Protocol.MaxCameraBlock || n > r.Remaining) Malformed("HELLO camera block length " + n + " exceeds the message");
                byte[] block = r.Bytes((int)n, "HELLO camera block");
                int used;
                try { used = CameraBlock.BlockLength(block, 0, block.Length); }
                catch (ArgumentException e) { throw new ProtocolException(ErrorCode.Malformed, "HELLO " + e.Message); }
                if (used != n) Malformed("HELLO camera block has " + (n - used) + " trailing bytes");
                m.CameraBlock = block;
            }
            if ((flags & Protocol.HelloHasRigCamera) != 0) m.RigCamera = r.Pose("HELLO T_rig_camera");
            return m;
        }

        static Frame ReadFrame(ByteReader r)
        {
            var f = new Frame();
            f.Sequence = r.U64("FRAME sequence");
            f.HostTicks = r.I64("FRAME host ticks");
            byte flags = r.U8("FRAME flags");
            r.Skip(3, "FRAME reserved");
            f.Width = r.U16("FRAME width");
            f.Height = r.U16("FRAME height");
            if (f.Width < 1 || f.Height < 1 || f.Width > Protocol.MaxFrameSide || f.Height > Protocol.MaxFrameSide)
                Malformed("FRAME size " + f.Width + "x" + f.Height + " (each side 1 to 1024)");
            RigidPose T = r.Pose("FRAME T_world_rig");
            if ((flags & Protocol.FrameHasRigPose) != 0) f.RigPose = T;
            int n = f.Width * f.Height;
            if (r.Remaining != 4 * n)
                Malformed("FRAME " + f.Width + "x" + f.Height + " needs " + 4 * n + " image bytes, the message has " + r.Remaining);
            f.Depth = r.U16Array(n, "FRAME depth");
            f.ActiveBrightness = r.U16Array(n, "FRAME active brightness");
            return f;
        }

        static RoiMessage ReadRoi(ByteReader r)
        {
            var m = new RoiMessage();
            byte shape = r.U8("ROI shape");
            byte frame = r.U8("ROI frame");
            r.U16("ROI reserved");
            if (frame > 1) Malformed("ROI frame must be 0 (camera) or 1 (world)");
            m.Frame = (RegionFrame)frame;
            m.Shape = (RoiShape)shape;
            if (shape == 0) return m;
            if (shape == 1)
            {
                m.CenterMm = r.Vec3("ROI sphere centre");
                m.RadiusMm = Positive(r, "ROI sphere radius");
            }
            else if (shape == 2)
            {
                m.BoxPose = r.Pose("ROI box pose");
                m.HalfExtentsMm = r.Vec3("ROI box half extents");
                if (!(m.HalfExtentsMm.X > 0 && m.HalfExtentsMm.Y > 0 && m.HalfExtentsMm.Z > 0))
                    Malformed("ROI box half extents must be positive");
            }
            else
            {
                Malformed("ROI shape must be 0 (clear), 1 (sphere) or 2 (box), not " + shape);
            }
            return m;
        }

        static ToolPoints ReadToolPoints(ByteReader r)
        {
            var m = new ToolPoints();
            byte frame = r.U8("TOOL_POINTS frame");
            if (frame > 1) Malformed("TOOL_POINTS frame must be 0 (camera) or 1 (world)");
            m.Frame = (RegionFrame)frame;
            r.Skip(3, "TOOL_POINTS reserved");
            uint n = r.U32("TOOL_POINTS count");
            if (n > Protocol.MaxToolPoints) Malformed("TOOL_POINTS count " + n + " (at most 10000)");
            if (r.Remaining != 24L * n) Malformed("TOOL_POINTS count " + n + " does not match the message size");
            m.PointsMm = new double[3 * n];
            for (int i = 0; i < n; i++)
            {
                Vec3d p = r.Vec3("TOOL_POINTS point");
                m.PointsMm[3 * i] = p.X; m.PointsMm[3 * i + 1] = p.Y; m.PointsMm[3 * i + 2] = p.Z;
            }
            return m;
        }

        static PoseMessage ReadPose(ByteReader r)
        {
            var m = new PoseMessage();
            m.FrameSequence = r.U64("POSE frame sequence");
            m.HostTicks = r.I64("POSE host ticks");
            byte state = r.U8("POSE state");
            if (state > 2) Malformed("POSE state " + state);
            m.State = (TrackingState)state;
            m.Reason = (PoseReason)r.U8("POSE reason");   // unknown reasons kept as numbers
            m.Flags = (PoseFlags)r.U16("POSE flags");
            r.U32("POSE reserved");
            m.CameraModel = r.Pose("POSE T_camera_model");
            m.WorldModel = r.Pose("POSE T_world_model");
            m.RmseMm = r.F32("POSE rmse");
            m.InlierFraction = r.F32("POSE inlier fraction");
            m.LatencyMs = r.F32("POSE latency");
            m.ScenePoints = r.U32("POSE scene points");
            m.LinearVelocityMmS = r.Vec3f("POSE linear velocity");
            m.AngularVelocityDegS = r.Vec3f("POSE angular velocity");
            return m;
        }

        static double Positive(ByteReader r, string what)
        {
            double v = r.F64(what);
            if (!Vec3d.IsFiniteNumber(v) || v <= 0) Malformed(what + " must be a positive number");
            return v;
        }

        static void Malformed(string what) { throw new ProtocolException(ErrorCode.Malformed, what); }
    }
}
