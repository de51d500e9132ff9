// EasyRegSession against a scripted loopback server: viewer HELLO, events through Poll(),
// PING/PONG, ERROR handling and the reconnect policy, FRAME sending, a malformed server stream.
using System;
using System.Collections.Generic;
using System.Diagnostics;
using System.Net;
using System.Net.Sockets;
using System.Threading;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        static void PollUntil(EasyRegSession s, Func<bool> done, int timeoutMs = 5000)
        {
            var sw = Stopwatch.StartNew();
            while (!done() && sw.ElapsedMilliseconds < timeoutMs)
            {
                s.Poll();
                Thread.Sleep(2);
            }
            s.Poll();
        }

        static void SessionChecks()
        {
            ViewerSessionChecks();
            HeadsetSessionChecks();
            PolicyChecks();
            SessionRobustChecks();
        }

        static void ViewerSessionChecks()
        {
            using (var server = new FakeServer())
            {
                Hello hello1 = null, hello2 = null;
                bool sawPing = false, sawRoi = false, sawCommand = false;
                var script = FakeServer.Run(() =>
                {
                    using (var c = server.Accept())
                    {
                        hello1 = (Hello)c.Read().Message;
                        c.Send(new Welcome { Flags = 1, ServerName = "easyreg fake", Model = "m.ply", ModelPoints = 3 });
                        c.Send(new PoseMessage { FrameSequence = 7, HostTicks = 100, State = TrackingState.Tracking, Flags = PoseFlags.PoseValid });
                        c.Send(new StatusMessage { Json = "{\"state\":\"TRACKING\",\"event\":\"status\"}" });
                        while (!(sawPing && sawRoi && sawCommand))
                        {
                            DecodedMessage m = c.Read();
                            if (m.Message is Ping) { sawPing = true; c.Send(new Pong { ClientTicks = ((Ping)m.Message).ClientTicks, ServerTicks = 5 }); }
                            if (m.Message is RoiMessage) sawRoi = ((RoiMessage)m.Message).RadiusMm == 40;
                            if (m.Message is CommandMessage) sawCommand = ((CommandMessage)m.Message).Command == Command.Reset;
                        }
                        c.Send(new ErrorMessage { Code = ErrorCode.ShuttingDown, Text = "the server is stopping" });
                    }
                    using (var c = server.Accept())
                    {
                        hello2 = (Hello)c.Read().Message;
                        c.Send(new ErrorMessage { Code = ErrorCode.AuthFailed, Text = "wrong or missing token" });
                    }
                });

                var events = new List<string>();
                var disconnects = new List<DisconnectInfo>();
                Welcome welcome = null;
                double rtt = -1;
                int mainThread = Thread.CurrentThread.ManagedThreadId;
                bool allOnMain = true;
                var session = new EasyRegSession(new SessionOptions
                {
                    Port = server.Port, Role = SessionRole.Viewer, Token = "tok", Device = "dev", App = "app",
                    Reconnect = true, ReconnectDelayMs = 50, PingIntervalMs = 100, DeliverOnCallerThread = true,
                });
                Action onMain = () => allOnMain &= Thread.CurrentThread.ManagedThreadId == mainThread;
                session.Welcomed += w =>
                {
                    onMain(); welcome = w; events.Add("welcome");
                    session.SendRoiSphere(RegionFrame.World, 1, 2, 3, 40);
                    session.SendCommand(Command.Reset);
                };
                session.PoseReceived += p => { onMain(); events.Add("pose " + p.FrameSequence); };
                session.StatusReceived += s => { onMain(); events.Add("status " + s.State); };
                session.PongReceived += (p, ms) => { onMain(); rtt = ms; };
                session.ErrorReceived += e => { onMain(); events.Add("error " + e.CodeName); };
                session.Disconnected += d => { onMain(); disconnects.Add(d); events.Add("disconnected " + d.WillReconnect); };
                session.Start();
                PollUntil(session, () => disconnects.Count >= 2);
                Exception scriptError = script.Join();
                session.Stop();
                string seq = string.Join(", ", events.ToArray());

                Check("session viewer: server script ran", scriptError == null, scriptError == null ? "" : scriptError.Message);
                Check("session viewer HELLO: viewer flag, no camera, no rig pose, token/device/app",
                      hello1 != null && hello1.Viewer && hello1.CameraBlock == null && !hello1.RigCamera.HasValue && hello1.Token == "tok" && hello1.Device == "dev" && hello1.App == "app");
                Check("session viewer welcomed as a viewer", welcome != null && welcome.IsViewer && welcome.ServerName == "easyreg fake");
                Check("session events raised on the Poll() thread, in order",
                      allOnMain && seq.StartsWith("welcome, pose 7, status TRACKING", StringComparison.Ordinal), seq);
                Check("session viewer ROI, COMMAND and PING reached the server", sawRoi && sawCommand && sawPing);
                Check("session PONG round trip measured", rtt >= 0 && rtt < 2000, "rtt " + rtt);
                Check("session ERROR shutting_down: ErrorReceived, then Disconnected that will reconnect",
                      disconnects.Count >= 1 && disconnects[0].Error == ErrorCode.ShuttingDown && disconnects[0].WillReconnect && disconnects[0].WasWelcomed &&
                      seq.Contains("error shutting_down, disconnected True"), seq);
                Check("session reconnected with a new HELLO", hello2 != null && hello2.Viewer);
                Check("session auth_failed: Disconnected that will NOT reconnect",
                      disconnects.Count == 2 && disconnects[1].Error == ErrorCode.AuthFailed && !disconnects[1].WillReconnect && !disconnects[1].WasWelcomed,
                      disconnects.Count > 1 ? disconnects[1].Reason : seq);
                Check("session counters", session.PosesReceived == 1 && session.StatusesReceived == 1 && session.ConnectAttempts == 2 && !session.IsConnected);
                Throws<InvalidOperationException>("session viewer SendFrame refused locally", () => session.SendFrame(0, 0, new ushort[4], new ushort[4], 2, 2, null));
                Throws<InvalidOperationException>("session viewer SendToolPoints refused locally", () => session.SendToolPoints(RegionFrame.Camera, new double[] { 1, 2, 3 }));
            }
        }

        static void HeadsetSessionChecks()
        {
            using (var server = new FakeServer())
            {
                byte[] block = CameraBlock.Pinhole(4, 2, 2, 2, 1.5, 0.5);
                var rng = new Random(9);
                RigidPose rigCamera = RandomPose(rng), rig = RandomPose(rng);
                // Composed in float: off orthonormal by ~1e-3, which the server would refuse.
                var driftedRig = new RigidPose(rig.R00 * 1.001, rig.R01, rig.R02, rig.R10, rig.R11, rig.R12 + 0.0008, rig.R20, rig.R21, rig.R22 * 0.9995, rig.Tx, rig.Ty, rig.Tz);
                Hello hello = null;
                Frame frame = null;
                var script = FakeServer.Run(() =>
                {
                    using (var c = server.Accept())
                    {
                        hello = (Hello)c.Read().Message;
                        c.Send(new Welcome { ServerName = "easyreg fake" });
                        frame = c.ReadUntil<Frame>();
                        c.Send(new PoseMessage { FrameSequence = frame.Sequence, HostTicks = frame.HostTicks, State = TrackingState.Tracking, Flags = PoseFlags.PoseValid });
                        Thread.Sleep(100);
                        c.SendRaw(System.Text.Encoding.ASCII.GetBytes("HTTP/1.1 400 Bad Request\r\n\r\n"));
                        Thread.Sleep(200);
                    }
                });

                var welcomed = new ManualResetEvent(false);
                var gone = new ManualResetEvent(false);
                DisconnectInfo bye = null;
                PoseMessage pose = null;
                int poseThread = -1;
                var session = new EasyRegSession(new SessionOptions
                {
                    Port = server.Port, Role = SessionRole.Headset, CameraBlock = block, RigCamera = rigCamera,
                    Reconnect = false, DeliverOnCallerThread = false, PingIntervalMs = 0,
                });
                session.Welcomed += w => welcomed.Set();
                session.PoseReceived += p => { pose = p; poseThread = Thread.CurrentThread.ManagedThreadId; };
                session.Disconnected += d => { bye = d; gone.Set(); };
                Check("session not connected before Start: SendFrame false", !session.SendFrame(1, 2, new ushort[8], new ushort[8], 4, 2, null));
                session.Start();
                bool w1 = welcomed.WaitOne(5000);
                var depth = new ushort[] { 1, 2, 3, 4, 5, 6, 7, 8 };
                var ab = new ushort[] { 8, 7, 6, 5, 4, 3, 2, 1 };
                bool sent = w1 && session.SendFrame(77, 123456789, depth, ab, 4, 2, driftedRig);
                bool ended = gone.WaitOne(5000);
                Exception scriptError = script.Join();
                session.Stop();

                Check("session headset: server script ran", scriptError == null, scriptError == null ? "" : scriptError.Message);
                Check("session headset HELLO carries the camera block and T_rig_camera", hello != null && !hello.Viewer && Equal(hello.CameraBlock, block) &&
                      hello.RigCamera.HasValue && RigidPose.RotationAngleBetween(hello.RigCamera.Value, rigCamera) < 1e-9);
                Check("session SendFrame returned true and counted", sent && session.FramesSent == 1);
                Check("session FRAME fields reached the server", frame != null && frame.Sequence == 77 && frame.HostTicks == 123456789 && frame.Width == 4 && frame.Height == 2 &&
                      Equal(frame.Depth, depth) && Equal(frame.ActiveBrightness, ab));
                Check("session FRAME rig pose orthonormalised before sending", frame != null && frame.RigPose.HasValue && frame.RigPose.Value.OrthonormalityError < 1e-12 &&
                      RigidPose.RotationAngleBetween(frame.RigPose.Value, rig) < 0.2 * Math.PI / 180 && frame.RigPose.Value.Translation.Equals(rig.Translation));
                Check("session POSE raised on the reader thread (DeliverOnCallerThread false)", pose != null && pose.FrameSequence == 77 && poseThread != Thread.CurrentThread.ManagedThreadId);
                Check("session malformed server stream: Disconnected naming bad_magic, no reconnect", ended && bye != null && bye.Reason.Contains("bad_magic") && !bye.WillReconnect && !bye.Error.HasValue,
                      bye == null ? "no Disconnected" : bye.Reason);
                Check("session SendFrame after the close returns false", !session.SendFrame(78, 2, depth, ab, 4, 2, null));
            }
        }

        static void PolicyChecks()
        {
            // busy → retry with back-off → welcomed; a viewer welcomed as a headset → final.
            using (var server = new FakeServer())
            {
                var script = FakeServer.Run(() =>
                {
                    using (var c = server.Accept()) { c.Read(); c.Send(new ErrorMessage { Code = ErrorCode.Busy, Text = "4 viewers are connected already" }); }
                    using (var c = server.Accept()) { c.Read(); c.Send(new Welcome { ServerName = "old server", Flags = 0 }); Thread.Sleep(300); }
                });
                var disconnects = new List<DisconnectInfo>();
                int welcomes = 0;
                var session = new EasyRegSession(new SessionOptions { Port = server.Port, Role = SessionRole.Viewer, ReconnectDelayMs = 50, PingIntervalMs = 0 });
                session.Disconnected += d => disconnects.Add(d);
                session.Welcomed += w => welcomes++;
                session.Start();
                PollUntil(session, () => disconnects.Count >= 2);
                script.Join();
                session.Stop();
                Check("session busy: will reconnect", disconnects.Count >= 1 && disconnects[0].Error == ErrorCode.Busy && disconnects[0].WillReconnect);
                Check("session viewer welcomed without the viewer flag: final, says why", disconnects.Count == 2 && !disconnects[1].WillReconnect &&
                      disconnects[1].Reason.Contains("viewer") && welcomes == 0, disconnects.Count > 1 ? disconnects[1].Reason : "");
            }

            // No WELCOME within ConnectTimeoutMs.
            using (var server = new FakeServer())
            {
                var script = FakeServer.Run(() => { using (var c = server.Accept()) { c.Read(); Thread.Sleep(800); } });
                DisconnectInfo bye = null;
                var session = new EasyRegSession(new SessionOptions { Port = server.Port, ConnectTimeoutMs = 300, Reconnect = false, PingIntervalMs = 0 });
                session.Disconnected += d => bye = d;
                session.Start();
                PollUntil(session, () => bye != null);
                session.Stop();
                script.Join();
                Check("session no WELCOME within ConnectTimeoutMs: Disconnected says so", bye != null && bye.Reason.Contains("no WELCOME") && !bye.WillReconnect, bye == null ? "none" : bye.Reason);
            }

            // A refused connection, and Stop() during the back-off wait.
            int closedPort;
            var probe = new TcpListener(IPAddress.Loopback, 0);
            probe.Start();
            closedPort = ((IPEndPoint)probe.LocalEndpoint).Port;
            probe.Stop();
            {
                DisconnectInfo bye = null;
                var session = new EasyRegSession(new SessionOptions { Port = closedPort, Reconnect = false, PingIntervalMs = 0 });
                session.Disconnected += d => bye = d;
                session.Start();
                PollUntil(session, () => bye != null);
                session.Stop();
                Check("session refused connection: Disconnected, no reconnect", bye != null && !bye.WillReconnect && bye.Reason.Contains("failed"), bye == null ? "none" : bye.Reason);
            }
            {
                DisconnectInfo bye = null;
                var session = new EasyRegSession(new SessionOptions { Port = closedPort, Reconnect = true, ReconnectDelayMs = 5000, PingIntervalMs = 0 });
                session.Disconnected += d => bye = d;
                session.Start();
                PollUntil(session, () => bye != null);
                var sw = Stopwatch.StartNew();
                session.Stop();
                Check("session Stop() during the back-off returns at once", bye != null && bye.WillReconnect && sw.ElapsedMilliseconds < 1000, sw.ElapsedMilliseconds + " ms");
                Throws<InvalidOperationException>("session Start() twice refused", () => session.Start());
            }
            // A server that stops reading: the send times out and closes the connection, saying why.
            using (var server = new FakeServer())
            {
                var release = new ManualResetEvent(false);
                var script = FakeServer.Run(() =>
                {
                    using (var c = server.Accept()) { c.Read(); c.Send(new Welcome { ServerName = "stuck" }); release.WaitOne(10000); }
                });
                DisconnectInfo bye = null;
                var welcomed = new ManualResetEvent(false);
                var gone = new ManualResetEvent(false);
                var session = new EasyRegSession(new SessionOptions
                {
                    Port = server.Port, Reconnect = false, PingIntervalMs = 0, SendTimeoutMs = 300, DeliverOnCallerThread = false,
                    CameraBlock = CameraBlock.Pinhole(1024, 1024, 500, 500, 512, 512),
                });
                session.Welcomed += w => welcomed.Set();
                session.Disconnected += d => { bye = d; gone.Set(); };
                session.Start();
                welcomed.WaitOne(5000);
                var big = new ushort[1024 * 1024];
                var sw = Stopwatch.StartNew();
                int sentFrames = 0;
                while (sentFrames < 200 && session.SendFrame((ulong)sentFrames, sentFrames, big, big, 1024, 1024, null)) sentFrames++;
                long blockedMs = sw.ElapsedMilliseconds;
                gone.WaitOne(5000);
                release.Set();
                script.Join();
                session.Stop();
                Check("session send timeout: SendFrame turns false, Disconnected says the server is not reading",
                      sentFrames < 200 && bye != null && bye.Reason.Contains("not reading") && !bye.WillReconnect,
                      sentFrames + " frames in " + blockedMs + " ms; " + (bye == null ? "no Disconnected" : bye.Reason));
            }
            Throws<ArgumentException>("session viewer options with a camera block refused", () => new EasyRegSession(new SessionOptions { Role = SessionRole.Viewer, CameraBlock = CameraBlock.Pinhole(2, 2, 1, 1, 1, 1) }));
            Throws<ArgumentException>("session bad camera block refused before connecting", () => new EasyRegSession(new SessionOptions { CameraBlock = new byte[] { 1, 2, 0, 2, 0 } }));
        }
    }
}
