// EasyRegSession robustness: a camera block too big for HELLO refused up front, no exception
// escaping the reader thread, Stop() on the reader thread then Dispose() elsewhere still joining,
// a full event queue dropping its oldest POSEs, and the ERRORs that end the session.
using System;
using System.Collections.Generic;
using System.Threading;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        static void SessionRobustChecks()
        {
            // A valid 600x600 unit-ray table is 4,320,005 bytes: over HELLO's 4 MiB.
            byte[] tooBig = CameraBlock.UnitRayTable(600, 600, UnitRays(600, 600));
            Throws<ArgumentException>("session camera block over 4 MiB refused in the constructor",
                                      () => new EasyRegSession(new SessionOptions { CameraBlock = tooBig }));

            // The options are plain fields: set after the constructor, the block fails on the reader
            // thread. That must end in Disconnected, not an unhandled exception that kills the app.
            using (var server = new FakeServer())
            {
                var script = FakeServer.Run(() => { using (var c = server.Accept()) { try { c.Read(); } catch (System.IO.IOException) { } } });
                var gone = new ManualResetEvent(false);
                DisconnectInfo bye = null;
                var session = new EasyRegSession(new SessionOptions { Port = server.Port, Reconnect = true, ReconnectDelayMs = 50, PingIntervalMs = 0, DeliverOnCallerThread = false });
                session.Options.CameraBlock = tooBig;
                session.Disconnected += d => { bye = d; gone.Set(); };
                session.Start();
                gone.WaitOne(5000);
                Thread.Sleep(200);   // a reconnect would have come by now
                session.Stop();
                script.Join();
                Check("session exception on the reader thread: Disconnected with its message, final",
                      bye != null && bye.Reason.Contains("ArgumentException") && bye.Reason.Contains("4 MiB") && !bye.WillReconnect && session.ConnectAttempts == 1,
                      bye == null ? "no Disconnected" : bye.Reason + ", " + session.ConnectAttempts + " attempts");
            }

            // Stop() from a handler on the reader thread cannot join; Dispose() from here must.
            using (var server = new FakeServer())
            {
                var script = FakeServer.Run(() =>
                {
                    using (var c = server.Accept())
                    {
                        c.Read();
                        c.Send(new Welcome { ServerName = "easyreg fake" });
                        try { c.Read(); } catch (System.IO.IOException) { }
                    }
                });
                var stoppedInHandler = new ManualResetEvent(false);
                bool handlerFinished = false;
                var session = new EasyRegSession(new SessionOptions { Port = server.Port, PingIntervalMs = 0, DeliverOnCallerThread = false });
                session.Welcomed += w => { session.Stop(); stoppedInHandler.Set(); };
                session.Disconnected += d => { Thread.Sleep(300); handlerFinished = true; };   // slow, so a Dispose that does not join returns first
                session.Start();
                bool stopped = stoppedInHandler.WaitOne(5000);
                session.Dispose();
                Check("session Stop() on the reader thread, then Dispose(): Dispose joins the thread", stopped && handlerFinished);
                script.Join();
            }

            // A full queue (Poll not called): the oldest POSEs go, the newest are delivered.
            using (var server = new FakeServer())
            {
                var release = new ManualResetEvent(false);
                var script = FakeServer.Run(() =>
                {
                    using (var c = server.Accept())
                    {
                        c.Read();
                        c.Send(new Welcome { ServerName = "easyreg fake" });
                        for (int i = 1; i <= 10; i++)
                            c.Send(new PoseMessage { FrameSequence = (ulong)i, HostTicks = i, State = TrackingState.Tracking, Flags = PoseFlags.PoseValid });
                        release.WaitOne(5000);
                    }
                });
                var events = new List<string>();
                var session = new EasyRegSession(new SessionOptions { Port = server.Port, Reconnect = false, PingIntervalMs = 0, MaxQueuedEvents = 4 });
                session.Welcomed += w => events.Add("welcome");
                session.PoseReceived += m => events.Add("pose " + m.FrameSequence);
                session.Start();
                var sw = System.Diagnostics.Stopwatch.StartNew();
                while (session.DroppedEvents < 7 && sw.ElapsedMilliseconds < 5000) Thread.Sleep(2);
                session.Poll();
                release.Set();
                session.Stop();
                script.Join();
                string seq = string.Join(", ", events.ToArray());
                Check("session full queue drops the oldest POSEs: WELCOME kept, then the 3 newest", seq == "welcome, pose 8, pose 9, pose 10" && session.DroppedEvents == 7,
                      seq + "; dropped " + session.DroppedEvents);
            }

            // A client/server mismatch that retrying cannot fix ends the session, like auth_failed.
            foreach (ErrorCode code in new[] { ErrorCode.UnexpectedMessage, ErrorCode.Malformed })
            {
                using (var server = new FakeServer())
                {
                    var script = FakeServer.Run(() =>
                    {
                        using (var c = server.Accept()) { c.Read(); c.Send(new ErrorMessage { Code = code, Text = "refused" }); }
                    });
                    DisconnectInfo bye = null;
                    var session = new EasyRegSession(new SessionOptions { Port = server.Port, Reconnect = true, ReconnectDelayMs = 50, PingIntervalMs = 0 });
                    session.Disconnected += d => bye = d;
                    session.Start();
                    PollUntil(session, () => bye != null);
                    Thread.Sleep(300);   // a reconnect would have come by now
                    session.Poll();
                    session.Stop();
                    script.Join();
                    Check("session ERROR " + ErrorCodes.Name(code) + ": final, no reconnect",
                          bye != null && bye.Error == code && !bye.WillReconnect && session.ConnectAttempts == 1,
                          bye == null ? "no Disconnected" : bye.Reason + ", " + session.ConnectAttempts + " attempts");
                }
            }
        }

        /// <summary>Forward-looking unit rays for a width x height table (x y z per pixel).</summary>
        static float[] UnitRays(int width, int height)
        {
            var xyz = new float[3 * width * height];
            for (int i = 0; i < width * height; i++) xyz[3 * i + 2] = 1;
            return xyz;
        }
    }
}
