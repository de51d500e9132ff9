// Codec: every message type round trips, the StreamDecoder works byte by byte, and the
// decoder refuses what the server's decoder refuses, with the same code.
using System;
using System.Collections.Generic;
using System.Text;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        static T RoundTrip<T>(T m, uint seq = 5) where T : Message
        {
            byte[] bytes = MessageCodec.Encode(m, seq);
            MessageCodec.Header h = MessageCodec.DecodeHeader(bytes, 0);
            if (h.Type != m.Type || h.Sequence != seq || h.PayloadBytes != bytes.Length - 16)
                throw new Exception("header mismatch for " + m.Type);
            return (T)MessageCodec.Decode(h.Type, bytes, 16, bytes.Length - 16);
        }

        static byte[] WithHeader(ushort type, byte[] payload, ushort version = 1, string magic = "EZRG")
        {
            var b = new byte[16 + payload.Length];
            Encoding.ASCII.GetBytes(magic, 0, 4, b, 0);
            b[4] = (byte)version; b[5] = (byte)(version >> 8);
            b[6] = (byte)type; b[7] = (byte)(type >> 8);
            uint n = (uint)payload.Length;
            b[8] = (byte)n; b[9] = (byte)(n >> 8); b[10] = (byte)(n >> 16); b[11] = (byte)(n >> 24);
            Buffer.BlockCopy(payload, 0, b, 16, payload.Length);
            return b;
        }

        /// <summary>The code a StreamDecoder refuses these bytes with, or null.</summary>
        static ErrorCode? StreamRefusal(byte[] bytes)
        {
            var d = new StreamDecoder();
            try
            {
                d.Feed(bytes, 0, bytes.Length);
                DecodedMessage m;
                while (d.TryNext(out m)) { }
                return null;
            }
            catch (ProtocolException e) { return e.Code; }
        }

        static void Refused(string name, byte[] bytes, ErrorCode expected, string mustMention = null)
        {
            var d = new StreamDecoder();
            try
            {
                d.Feed(bytes, 0, bytes.Length);
                DecodedMessage m;
                while (d.TryNext(out m)) { }
                Check(name, false, "accepted");
            }
            catch (ProtocolException e)
            {
                bool mentions = mustMention == null || e.Message.Contains(mustMention);
                Check(name, e.Code == expected && mentions, "got " + ErrorCodes.Name(e.Code) + " (" + e.Message + "), expected " + ErrorCodes.Name(expected) +
                      (mustMention != null ? " naming '" + mustMention + "'" : ""));
            }
        }

        static byte[] Payload(Message m)
        {
            byte[] b = MessageCodec.Encode(m, 0);
            var p = new byte[b.Length - 16];
            Buffer.BlockCopy(b, 16, p, 0, p.Length);
            return p;
        }

        static void CodecChecks()
        {
            var rng = new Random(3);
            RigidPose A = RandomPose(rng), B = RandomPose(rng);

            // Byte layout, as tests/test_protocol.cpp pins it.
            byte[] ping = MessageCodec.Encode(new Ping { ClientTicks = 0x0102030405060708 }, 0x0A0B0C0D);
            Check("codec PING bytes: EZRG, v1, type 6, length 8, seq LE, payload LE",
                  ping.Length == 24 && ping[0] == 'E' && ping[3] == 'G' && ping[4] == 1 && ping[5] == 0 && ping[6] == 0x06 && ping[8] == 8 &&
                  ping[12] == 0x0D && ping[15] == 0x0A && ping[16] == 0x08 && ping[23] == 0x01);
            Check("codec caps as protocol.md §1", Protocol.MaxPayload(MessageType.Hello) == 4197483 && Protocol.MaxPayload(MessageType.Frame) == 4194424 &&
                  Protocol.MaxPayload(MessageType.Roi) == 124 && Protocol.MaxPayload(MessageType.ToolPoints) == 240008 && Protocol.MaxPayload(MessageType.Command) == 4 &&
                  Protocol.MaxPayload(MessageType.Ping) == 8 && Protocol.MaxPayload(MessageType.Welcome) == 2060 && Protocol.MaxPayload(MessageType.Error) == 1028 &&
                  Protocol.MaxPayload(MessageType.Pose) == 260 && Protocol.MaxPayload(MessageType.Status) == 65540 && Protocol.MaxPayload(MessageType.Pong) == 16);

            // HELLO: headset with camera + rig pose, and viewer (flags bit 2 only).
            byte[] block = CameraBlock.Pinhole(512, 512, 250, 251, 255.5, 256.5, 0.1, -0.01, 0.001, 0.002, 0.0001);
            var hello = new Hello { Token = "sëcret", Device = "HoloLens 2", App = "test", CameraBlock = block, RigCamera = A };
            Hello h2 = RoundTrip(hello);
            Check("codec HELLO headset round trip", h2.Token == hello.Token && h2.Device == hello.Device && h2.App == hello.App && !h2.Viewer &&
                  Equal(h2.CameraBlock, block) && h2.RigCamera.HasValue && Same(h2.RigCamera.Value, A));
            byte[] hp = Payload(hello);
            Check("codec HELLO headset flags = 3", hp[2 + 7 + 2 + 10 + 2 + 4] == 3);
            var viewer = new Hello { Token = "t", Device = "d", App = "a", Viewer = true };
            byte[] vp = Payload(viewer);
            Check("codec viewer HELLO: 7 + strings bytes, flags = 4", vp.Length == 10 && vp[9] == 4);
            Hello v2 = RoundTrip(viewer);
            Check("codec viewer HELLO round trip", v2.Viewer && v2.CameraBlock == null && !v2.RigCamera.HasValue && v2.Token == "t");
            Throws<ArgumentException>("codec viewer HELLO with a camera block is not encoded", () => MessageCodec.Encode(new Hello { Viewer = true, CameraBlock = block }, 0));
            Refused("codec viewer HELLO with flags 4|1 refused (malformed)", WithHeader(0x01, new byte[] { 0, 0, 0, 0, 0, 0, 5, 77, 0, 0, 0 }), ErrorCode.Malformed, "viewer");
            Refused("codec HELLO flags bit 3 refused (malformed)", WithHeader(0x01, new byte[] { 0, 0, 0, 0, 0, 0, 8 }), ErrorCode.Malformed, "flags");
            Refused("codec HELLO string of 1023+ bytes claimed refused", WithHeader(0x01, new byte[] { 0xFF, 0x03, (byte)'a' }), ErrorCode.Malformed);
            Refused("codec HELLO camera block length beyond the message refused",
                    WithHeader(0x01, new byte[] { 0, 0, 0, 0, 0, 0, 1, 77, 0, 0, 0, 2, 0xFF, 0xFF, 0xFF, 0xFF }), ErrorCode.Malformed);
            byte[] rays = CameraBlock.UnitRayTable(2, 2, new float[] { 0, 0, 1, 0.6f, 0, 0.8f, 0, 0.6f, 0.8f, 0, 0, 0 });
            Check("codec camera block kind 1 is 5 + 12·w·h bytes", rays.Length == 5 + 48 && rays[0] == 1 && rays[1] == 2 && rays[3] == 2);
            var table = new float[3 * 512 * 512];
            for (int i = 0; i < 512 * 512; i++) { table[3 * i] = 0.6f; table[3 * i + 2] = 0.8f; }
            table[3 * 513 + 1] = -0.25f;
            byte[] ahat = CameraBlock.UnitRayTable(512, 512, table);
            Check("codec 512x512 unit-ray table is 3,145,733 bytes, rays little-endian f32",
                  ahat.Length == 3145733 && BitConverter.ToSingle(ahat, 5) == 0.6f && BitConverter.ToSingle(ahat, 5 + 12 * 513 + 4) == -0.25f && CameraBlock.BlockLength(ahat, 0, ahat.Length) == ahat.Length);
            Check("codec camera block kind 2 is 77 bytes", block.Length == 77 && block[0] == 2);
            Throws<ArgumentException>("codec camera block 1x2 refused", () => CameraBlock.Pinhole(1, 2, 1, 1, 0, 0));
            Throws<ArgumentException>("codec camera block 1025x2 refused", () => CameraBlock.UnitRayTable(1025, 2, new float[3 * 2050]));
            Throws<ArgumentException>("codec unit-ray table of the wrong length refused", () => CameraBlock.UnitRayTable(2, 2, new float[11]));
            Throws<ArgumentException>("codec camera block of unknown kind refused", () => CameraBlock.BlockLength(new byte[] { 9, 2, 0, 2, 0 }, 0, 5));

            // FRAME 3x2 with and without rig pose.
            var depth = new ushort[] { 0, 1, 500, 4093, 4095, 65535 };
            var ab = new ushort[] { 6, 5, 4, 3, 2, 1 };
            var frame = new Frame { Sequence = ulong.MaxValue - 1, HostTicks = -5, RigPose = B, Width = 3, Height = 2, Depth = depth, ActiveBrightness = ab };
            byte[] fb = MessageCodec.Encode(frame, 9);
            Check("codec FRAME 3x2 is 16 + 120 + 4·6 bytes", fb.Length == 16 + 120 + 24);
            Frame f2 = RoundTrip(frame);
            Check("codec FRAME round trip", f2.Sequence == frame.Sequence && f2.HostTicks == -5 && f2.Width == 3 && f2.Height == 2 && f2.RigPose.HasValue &&
                  Same(f2.RigPose.Value, B) && Equal(f2.Depth, depth) && Equal(f2.ActiveBrightness, ab));
            frame.RigPose = null;
            f2 = RoundTrip(frame);
            Check("codec FRAME without rig pose: flag clear, identity on the wire", !f2.RigPose.HasValue && fb[16 + 16] == 1 && Payload(frame)[16] == 0);
            Throws<ArgumentException>("codec FRAME arrays not matching w x h not encoded", () => MessageCodec.Encode(new Frame { Width = 2, Height = 2, Depth = depth, ActiveBrightness = ab }, 0));

            // ROI: clear, sphere, box.
            RoiMessage r = RoundTrip(RoiMessage.Clear(RegionFrame.World));
            Check("codec ROI clear round trip (4 bytes)", r.Shape == RoiShape.Clear && r.Frame == RegionFrame.World && Payload(RoiMessage.Clear(RegionFrame.World)).Length == 4);
            var sphere = RoiMessage.Sphere(RegionFrame.Camera, new Vec3d(1.5, -2.25, 400), 55.5);
            r = RoundTrip(sphere);
            Check("codec ROI sphere round trip (36 bytes)", r.Shape == RoiShape.Sphere && r.Frame == RegionFrame.Camera && r.CenterMm.Equals(sphere.CenterMm) &&
                  r.RadiusMm == 55.5 && Payload(sphere).Length == 36);
            var box = RoiMessage.Box(RegionFrame.World, A, new Vec3d(10, 20, 30));
            r = RoundTrip(box);
            Check("codec ROI box round trip (124 bytes)", r.Shape == RoiShape.Box && Same(r.BoxPose, A) && r.HalfExtentsMm.Equals(new Vec3d(10, 20, 30)) && Payload(box).Length == 124);
            Refused("codec ROI shape 7 refused", WithHeader(0x03, new byte[] { 7, 0, 0, 0 }), ErrorCode.Malformed, "shape");
            Refused("codec ROI frame 2 refused", WithHeader(0x03, new byte[] { 0, 2, 0, 0 }), ErrorCode.Malformed, "frame");
            Refused("codec ROI sphere radius 0 refused", WithHeader(0x03, Payload(RoiMessage.Sphere(RegionFrame.Camera, Vec3d.Zero, 0))), ErrorCode.Malformed, "radius");
            Refused("codec ROI box half extent -1 refused", WithHeader(0x03, Payload(RoiMessage.Box(RegionFrame.Camera, A, new Vec3d(1, -1, 1)))), ErrorCode.Malformed, "half extents");

            // TOOL_POINTS
            var tools = new ToolPoints { Frame = RegionFrame.World, PointsMm = new double[] { 1, 2, 3, -4, -5, -6.5 } };
            ToolPoints t2 = RoundTrip(tools);
            Check("codec TOOL_POINTS round trip", t2.Frame == RegionFrame.World && Equal(t2.PointsMm, tools.PointsMm) && t2.Count == 2 && t2[1].Z == -6.5);
            Refused("codec TOOL_POINTS count 5 with no points refused", WithHeader(0x04, new byte[] { 0, 0, 0, 0, 5, 0, 0, 0 }), ErrorCode.Malformed, "count");
            var list = new List<double[]> { new double[] { 1, 2, 3 }, new double[] { 4, 5, 6 } };
            Check("codec ToolPoints.Flatten", Equal(ToolPoints.Flatten(list), new double[] { 1, 2, 3, 4, 5, 6 }));

            // COMMAND, PING, PONG
            foreach (Command c in new[] { Command.RegisterNow, Command.Reset, Command.Pause, Command.Resume })
                Check("codec COMMAND " + Commands.Name(c) + " round trip", RoundTrip(new CommandMessage { Command = c }).Command == c);
            Refused("codec COMMAND 9 refused", WithHeader(0x05, new byte[] { 9, 0, 0, 0 }), ErrorCode.Malformed, "COMMAND");
            Check("codec PING round trip", RoundTrip(new Ping { ClientTicks = long.MinValue + 3 }).ClientTicks == long.MinValue + 3);
            Pong pg = RoundTrip(new Pong { ClientTicks = 77, ServerTicks = -88 });
            Check("codec PONG round trip", pg.ClientTicks == 77 && pg.ServerTicks == -88);

            // WELCOME with the viewer flag; an old server's 0.
            Welcome w = RoundTrip(new Welcome { Flags = 1, ServerName = "easyreg 0.9", Model = "spine.ply", ModelPoints = 123456 });
            Check("codec WELCOME viewer round trip", w.IsViewer && w.Flags == 1 && w.ServerName == "easyreg 0.9" && w.Model == "spine.ply" && w.ModelPoints == 123456);
            Check("codec WELCOME flags 0 is not a viewer", !RoundTrip(new Welcome { ServerName = "x" }).IsViewer);
            byte[] wrongVersion = Payload(new Welcome { ServerName = "x" });
            wrongVersion[0] = 2;
            Refused("codec WELCOME version 2 refused as unsupported_version", WithHeader(0x41, wrongVersion), ErrorCode.UnsupportedVersion);

            // ERROR, including codes this build doesn't know.
            ErrorMessage e = RoundTrip(new ErrorMessage { Code = ErrorCode.ShuttingDown, Text = "the server is stopping" });
            Check("codec ERROR round trip, shutting_down = 13", e.Code == ErrorCode.ShuttingDown && (int)e.Code == 13 && e.CodeName == "shutting_down" && e.Text == "the server is stopping");
            // The server has no code 14: it is an unknown code like any other, not "bad_camera".
            ErrorCode parsed;
            Check("codec ERROR 16 is unknown (code_16), \"no_such_code\" does not parse, bad_camera and superseded do",
                  ErrorCodes.Name((ErrorCode)16) == "code_16" && !ErrorCodes.TryParse("no_such_code", out parsed) &&
                  ErrorCodes.TryParse("bad_camera", out parsed) && parsed == ErrorCode.BadCamera &&
                  ErrorCodes.TryParse("superseded", out parsed) && parsed == ErrorCode.Superseded &&
                  ErrorCodes.TryParse("shutting_down", out parsed) && parsed == ErrorCode.ShuttingDown);
            e = RoundTrip(new ErrorMessage { Code = (ErrorCode)99, Text = "future" });
            Check("codec ERROR unknown code kept as its number", (int)e.Code == 99 && ErrorCodes.Name(e.Code) == "code_99");
            string[] names = { "bad_magic", "unsupported_version", "too_large", "malformed", "unknown_type", "auth_failed", "busy", "timeout",
                               "unexpected_message", "no_camera", "bad_frame", "internal", "shutting_down" };
            bool allNames = true;
            for (int i = 0; i < names.Length; i++) allNames &= ErrorCodes.Name((ErrorCode)(i + 1)) == names[i];
            Check("codec ErrorCodes.Name gives the server's snake_case names 1..13", allNames);

            // POSE
            var pose = new PoseMessage
            {
                FrameSequence = 42, HostTicks = 133700000000, State = TrackingState.Tracking, Reason = PoseReason.None,
                Flags = PoseFlags.PoseValid | PoseFlags.WorldPose | PoseFlags.VelocityValid | PoseFlags.Registered,
                CameraModel = A, WorldModel = B, RmseMm = 0.75f, InlierFraction = 0.9f, LatencyMs = 21.5f, ScenePoints = 4321,
                LinearVelocityMmS = new Vec3d(1.5, -2.5, 3.25), AngularVelocityDegS = new Vec3d(-0.5, 0.25, 10),
            };
            Check("codec POSE payload is 256 bytes", Payload(pose).Length == 256);
            PoseMessage p2 = RoundTrip(pose);
            Check("codec POSE round trip", p2.FrameSequence == 42 && p2.HostTicks == pose.HostTicks && p2.State == TrackingState.Tracking && p2.Flags == pose.Flags &&
                  Same(p2.CameraModel, A) && Same(p2.WorldModel, B) && p2.RmseMm == 0.75f && p2.InlierFraction == 0.9f && p2.LatencyMs == 21.5f &&
                  p2.ScenePoints == 4321 && p2.LinearVelocityMmS.Equals(pose.LinearVelocityMmS) && p2.AngularVelocityDegS.Equals(pose.AngularVelocityDegS) &&
                  p2.PoseValid && p2.WorldPose && p2.VelocityValid && p2.Registered && !p2.CatchUp && p2.IsTracking);
            pose.Reason = (PoseReason)200;
            Check("codec POSE unknown reason tolerated", (int)RoundTrip(pose).Reason == 200 && PoseReasons.Name((PoseReason)200) == "reason_200");
            byte[] pp = Payload(pose);
            pp[16] = 3;
            Refused("codec POSE state 3 refused", WithHeader(0x43, pp), ErrorCode.Malformed, "state");
            pose.CameraModel = new RigidPose(1.1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0);   // scaled: not rigid
            Refused("codec POSE non-rigid T_camera_model refused, naming it", WithHeader(0x43, Payload(pose)), ErrorCode.Malformed, "T_camera_model");
            pose.CameraModel = new RigidPose(-1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0);    // orthonormal, det −1
            Refused("codec POSE reflection (det < 0) refused", WithHeader(0x43, Payload(pose)), ErrorCode.Malformed, "T_camera_model");
            pose.CameraModel = A;
            pose.WorldModel = new RigidPose(1, 0, 0, 0, 1, 0, 0, 0, 1, double.NaN, 0, 0);
            Refused("codec POSE non-finite T_world_model refused", WithHeader(0x43, Payload(pose)), ErrorCode.Malformed, "T_world_model");
            pose.WorldModel = B;
            var truncated = new byte[255];
            Buffer.BlockCopy(Payload(pose), 0, truncated, 0, 255);
            Refused("codec POSE truncated (255 bytes) refused", WithHeader(0x43, truncated), ErrorCode.Malformed);

            // STATUS
            var status = new StatusMessage { Json = "{\"state\":\"TRACKING\",\"event\":\"status\",\"rmse_mm\":0.8,\"message\":\"ok é\"}" };
            StatusMessage s2 = RoundTrip(status);
            Check("codec STATUS round trip and helpers", s2.Json == status.Json && s2.State == "TRACKING" && s2.Event == "status" && s2.Message == "ok é" &&
                  s2.GetNumber("rmse_mm") == 0.8);
            byte[] sp = Payload(status);
            sp[0]++;
            Refused("codec STATUS length mismatch refused", WithHeader(0x44, sp), ErrorCode.Malformed, "STATUS");
            Check("codec STATUS bad JSON: empty Fields, ParseError set", new StatusMessage { Json = "{oops" }.Fields.Count == 0 && new StatusMessage { Json = "[1]" }.ParseError != null);

            // Header refusals, in the server's order, before any payload is buffered.
            Refused("codec bad magic refused", WithHeader(0x06, new byte[8], 1, "EZRX"), ErrorCode.BadMagic);
            Refused("codec version 2 refused", WithHeader(0x06, new byte[8], 2), ErrorCode.UnsupportedVersion);
            Refused("codec type 0x99 refused", WithHeader(0x99, new byte[10]), ErrorCode.UnknownType);
            byte[] huge = WithHeader(0x02, new byte[0]);
            huge[8] = 0xF0; huge[9] = 0xFF; huge[10] = 0xFF; huge[11] = 0xFF;
            Check("codec FRAME length 0xFFFFFFF0 refused as too_large from the header alone", StreamRefusal(huge) == ErrorCode.TooLarge);
            byte[] bigPose = WithHeader(0x43, new byte[0]);
            bigPose[8] = 5; bigPose[9] = 1;   // 261 > 260
            Check("codec POSE length 261 refused as too_large", StreamRefusal(bigPose) == ErrorCode.TooLarge);
            Refused("codec PING of 9 bytes refused as too_large (its cap is 8)", WithHeader(0x06, new byte[9]), ErrorCode.TooLarge);
            Refused("codec ROI clear with a trailing byte refused", WithHeader(0x03, new byte[5]), ErrorCode.Malformed, "trailing");
            Refused("codec WELCOME with a trailing byte refused", WithHeader(0x41, Concat(Payload(new Welcome { ServerName = "x" }), new byte[1])), ErrorCode.Malformed, "trailing");
            Refused("codec PING truncated refused", WithHeader(0x06, new byte[7]), ErrorCode.Malformed);

            // Strings are cut at 1024 bytes, on a character boundary.
            var longText = new string('é', 600);   // 1200 UTF-8 bytes
            ErrorMessage cut = RoundTrip(new ErrorMessage { Code = ErrorCode.Internal, Text = longText });
            Check("codec string cut to 1024 bytes on a character boundary", Encoding.UTF8.GetByteCount(cut.Text) == 1024 && cut.Text == new string('é', 512));

            // StreamDecoder fed one byte at a time.
            var all = new List<Message> { hello, viewer, RoiMessage.Clear(RegionFrame.Camera), sphere, box, tools, new CommandMessage { Command = Command.Pause },
                                          new Ping { ClientTicks = 1 }, new Welcome { ServerName = "s" }, new ErrorMessage { Code = ErrorCode.Busy, Text = "b" },
                                          p2, status, new Pong { ClientTicks = 2, ServerTicks = 3 } };
            all.Insert(2, new Frame { Sequence = 1, HostTicks = 2, Width = 3, Height = 2, Depth = depth, ActiveBrightness = ab, RigPose = A });
            var stream = new List<byte>();
            for (int i = 0; i < all.Count; i++) stream.AddRange(MessageCodec.Encode(all[i], (uint)(100 + i)));
            var dec = new StreamDecoder();
            var got = new List<DecodedMessage>();
            byte[] bytes = stream.ToArray();
            var one = new byte[1];
            for (int i = 0; i < bytes.Length; i++)
            {
                one[0] = bytes[i];
                dec.Feed(one, 0, 1);
                DecodedMessage m;
                while (dec.TryNext(out m)) got.Add(m);
            }
            bool order = got.Count == all.Count;
            for (int i = 0; order && i < all.Count; i++) order = got[i].Type == all[i].Type && got[i].Sequence == (uint)(100 + i);
            Check("codec StreamDecoder one byte at a time: all " + all.Count + " messages, in order, with sequences", order && dec.PendingBytes == 0, "got " + got.Count);
            var lastPose = got.Count > 12 ? got[11].Message as PoseMessage : null;
            Check("codec StreamDecoder message content intact", lastPose != null && Same(lastPose.WorldModel, B));

            // Orthonormalisation: a float-composed rotation comes back within 1e-12 and next to the original.
            RigidPose drift = new RigidPose(A.R00 * 1.002, A.R01, A.R02 + 0.001, A.R10, A.R11 * 0.999, A.R12, A.R20 - 0.0005, A.R21, A.R22, A.Tx, A.Ty, A.Tz);
            RigidPose fixedPose = drift.Orthonormalized();
            Check("pose Orthonormalized: ‖RᵀR−I‖ < 1e-12, det +1, translation kept", fixedPose.OrthonormalityError < 1e-12 && Math.Abs(fixedPose.Determinant - 1) < 1e-12 &&
                  fixedPose.Translation.Equals(A.Translation) && !drift.IsRigid == (drift.OrthonormalityError > 1e-3));
            Check("pose Orthonormalized stays close (< 0.2 deg)", RigidPose.RotationAngleBetween(fixedPose, A) < 0.2 * Math.PI / 180);
            Throws<ArgumentException>("pose Orthonormalized refuses a reflection", () => new RigidPose(-1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0).Orthonormalized());
            NearPose("pose inverse: T·T⁻¹ = I", A * A.Inverse(), RigidPose.Identity, 1e-12);
            NearPose("pose wire rows round trip", RigidPose.FromWireRows(A.ToWireRows()), A, 0);
            NearVec("pose rotation vector round trip", RigidPose.FromRotationVector(new Vec3d(0.3, -0.2, 1.1), Vec3d.Zero).RotationVector(), new Vec3d(0.3, -0.2, 1.1), 1e-12);
            Near("pose rotation angle between Rz(10°) and Rz(40°) = 30°",
                 RigidPose.RotationAngleBetween(RigidPose.FromRotationVector(new Vec3d(0, 0, 10 * Math.PI / 180), Vec3d.Zero),
                                                RigidPose.FromRotationVector(new Vec3d(0, 0, 40 * Math.PI / 180), Vec3d.Zero)) * 180 / Math.PI, 30, 1e-9);
        }

        static byte[] Concat(byte[] a, byte[] b)
        {
            var c = new byte[a.Length + b.Length];
            Buffer.BlockCopy(a, 0, c, 0, a.Length);
            Buffer.BlockCopy(b, 0, c, a.Length, b.Length);
            return c;
        }

        static bool Same(RigidPose a, RigidPose b)
        {
            double[] x = a.ToWireRows(), y = b.ToWireRows();
            for (int i = 0; i < 12; i++) if (x[i] != y[i]) return false;
            return true;
        }

        static bool Equal<T>(T[] a, T[] b)
        {
            if (a == null || b == null || a.Length != b.Length) return false;
            var cmp = EqualityComparer<T>.Default;
            for (int i = 0; i < a.Length; i++) if (!cmp.Equals(a[i], b[i])) return false;
            return true;
        }
    }
}
