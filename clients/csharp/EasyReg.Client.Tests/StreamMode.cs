// `stream`: plays a recording to a server as a headset would — HELLO with the recording's camera
// block and T_rig_camera, its events before the records they name, every frame with its own
// sequence and host ticks, paced by those ticks — and writes what comes back as JSON lines.
using System;
using System.Collections.Generic;
using System.Diagnostics;
using System.Threading;

namespace EasyReg.Client.Tests
{
    public static class StreamMode
    {
        public static int Run(Args args)
        {
            string host = args.Require("--host");
            int port = args.Port("--port");
            string recordingPath = args.Require("--recording");
            string eventsPath = args.Get("--events");
            string token = args.Get("--token", "");
            bool noCamera = args.Flag("--no-camera");
            bool fast = args.Flag("--as-fast-as-possible");
            string posesPath = args.Require("--poses");
            string displayPath = args.Get("--display");
            double displayHz = args.Number("--display-hz", 60);
            double lingerS = args.Number("--linger-s", 3);
            args.Finish();
            if (!(displayHz > 0 && displayHz <= 1000)) throw new UsageException("--display-hz must be in (0, 1000]");
            if (lingerS < 0) throw new UsageException("--linger-s must be ≥ 0");

            using (var recording = new RecordingReader(recordingPath))
            using (var posesOut = new JsonLinesWriter(posesPath))
            using (JsonLinesWriter displayOut = displayPath != null ? new JsonLinesWriter(displayPath) : null)
            {
                List<RecordedEvent> events = eventsPath != null ? EventsFile.Read(eventsPath) : new List<RecordedEvent>();
                RecordedFrame first = recording.Next();
                if (first == null) throw new InvalidOperationException(recordingPath + ": the recording has no intact frame");
                var run = new Streamer(recording, first, events, fast);
                return run.Go(host, port, token, noCamera, posesOut, displayOut, displayHz, lingerS);
            }
        }

        sealed class Streamer
        {
            readonly RecordingReader recording;
            readonly RecordedFrame first;
            readonly List<RecordedEvent> events;
            readonly bool fast;
            readonly List<string> errors = new List<string>();
            long clockStartTicks;                 // host-tick clock when the first frame was sent
            volatile bool clockRunning;
            readonly HashSet<ulong> answered = new HashSet<ulong>();   // frame sequences with a POSE (main thread)
            readonly ManualResetEvent welcomedOrClosed = new ManualResetEvent(false);
            volatile bool welcomed, closed, abort, senderDone;
            long framesSent;
            long poses, tracking, statuses;
            ulong lastSentSequence;
            string senderError;

            public Streamer(RecordingReader recording, RecordedFrame first, List<RecordedEvent> events, bool fast)
            {
                this.recording = recording;
                this.first = first;
                this.events = events;
                this.fast = fast;
            }

            /// <summary>The recording's clock: the first frame's ticks + wall time since it was sent.</summary>
            long NowTicks()
            {
                return first.HostTicks + (clockRunning ? ElapsedTicks() : 0);
            }

            long ElapsedTicks() { return DisplayPosePredictor.NowHostTicks() - Interlocked.Read(ref clockStartTicks); }

            public int Go(string host, int port, string token, bool noCamera, JsonLinesWriter posesOut, JsonLinesWriter displayOut,
                          double displayHz, double lingerS)
            {
                RigidPose? rigCamera = recording.RigCamera;
                if (!rigCamera.HasValue)
                    foreach (RecordedEvent e in events)   // older recordings: session_start carries it
                        if (e.Type == "session_start" && e.RigCamera.HasValue) { rigCamera = e.RigCamera; break; }

                var options = new SessionOptions
                {
                    Host = host, Port = port, Token = token, Role = SessionRole.Headset,
                    Device = "EasyReg.Client.Tests", App = "EasyReg.Client.Tests stream",
                    CameraBlock = noCamera ? null : recording.CameraBlock,
                    RigCamera = rigCamera,
                    Reconnect = false,
                    DeliverOnCallerThread = true,
                    MaxQueuedEvents = 1 << 20,   // this loop polls often; never drop a POSE it must write
                };
                var predictor = new DisplayPosePredictor();
                using (var session = new EasyRegSession(options))
                {
                    session.Welcomed += w => { welcomed = true; welcomedOrClosed.Set(); };
                    session.PoseReceived += m =>
                    {
                        poses++;
                        if (m.IsTracking) tracking++;
                        posesOut.Write(Lines.Pose(m, NowTicks()));
                        predictor.Add(m, NowTicks());   // arrival on the clock Predict is given (the recording's)
                        answered.Add(m.FrameSequence);
                    };
                    session.StatusReceived += m => { statuses++; posesOut.Write(Lines.Status(m)); };
                    session.ErrorReceived += e => { lock (errors) errors.Add(e.CodeName + ": " + e.Text); };
                    session.Disconnected += d =>
                    {
                        if (!d.Error.HasValue && d.Reason != "stopped") lock (errors) errors.Add("disconnected: " + d.Reason);
                        closed = true;
                        welcomedOrClosed.Set();
                    };
                    session.Start();

                    var sender = new Thread(() => Send(session)) { IsBackground = true, Name = "stream sender" };
                    sender.Start();

                    double period = 1.0 / displayHz;
                    var wall = Stopwatch.StartNew();
                    double nextDisplay = 0;
                    double doneAt = -1;
                    while (true)
                    {
                        session.Poll();
                        double now = wall.Elapsed.TotalSeconds;
                        if (displayOut != null && clockRunning && now >= nextDisplay)
                        {
                            long t = NowTicks();
                            displayOut.Write(Lines.Display(t, predictor.Predict(t)));
                            nextDisplay += period;
                            if (nextDisplay < now) nextDisplay = now + period;   // fell behind: don't burst
                        }
                        if (closed) break;
                        if (senderDone)
                        {
                            if (doneAt < 0) doneAt = now;
                            if (answered.Contains(lastSentSequence) || framesSent == 0 || now - doneAt >= lingerS) break;
                        }
                        double wait = displayOut != null && clockRunning ? nextDisplay - wall.Elapsed.TotalSeconds : 0.005;
                        Thread.Sleep(TimeSpan.FromSeconds(Math.Max(0.0, Math.Min(0.005, wait))));
                    }

                    abort = true;
                    welcomedOrClosed.Set();
                    session.Stop();
                    sender.Join();
                    session.Poll();   // POSEs that arrived with the close, and the final Disconnected
                }
                if (senderError != null) errors.Add("sender: " + senderError);

                var summary = new JsonLine()
                    .Add("frames_sent", framesSent)
                    .Add("poses", poses)
                    .Add("tracking", tracking)
                    .Add("statuses", statuses)
                    .Add("welcomed", welcomed)
                    .Add("errors", errors)
                    .ToString();
                Console.Out.WriteLine(summary);
                Console.Out.Flush();
                return welcomed ? 0 : 1;
            }

            void Send(EasyRegSession session)
            {
                try
                {
                    welcomedOrClosed.WaitOne();
                    if (!welcomed || closed || abort) return;
                    int nextEvent = 0;
                    long index = 0;
                    RecordedFrame f = first;
                    while (f != null && !abort && !closed)
                    {
                        nextEvent = SendEvents(session, nextEvent, index);
                        if (!clockRunning)
                        {
                            Interlocked.Exchange(ref clockStartTicks, DisplayPosePredictor.NowHostTicks());
                            clockRunning = true;
                        }
                        else if (!fast)
                        {
                            // Real time by the recording's own clock: frame i goes at (ticks_i − ticks_0).
                            long due = f.HostTicks - first.HostTicks;
                            long left;
                            while (!abort && !closed && (left = due - ElapsedTicks()) > 0)
                                Thread.Sleep(TimeSpan.FromTicks(Math.Min(left, TimeSpan.TicksPerMillisecond * 20)));
                        }
                        if (abort || closed) break;
                        if (!session.SendFrame(f.Sequence, f.HostTicks, f.Depth, f.ActiveBrightness, f.Width, f.Height, f.RigPose)) break;
                        lastSentSequence = f.Sequence;
                        Interlocked.Increment(ref framesSent);
                        index++;
                        f = recording.Next();
                    }
                    if (!abort && !closed) SendEvents(session, nextEvent, long.MaxValue);   // events after the last record
                }
                catch (Exception e)
                {
                    senderError = e.Message;
                }
                finally
                {
                    senderDone = true;
                }
            }

            /// <summary>Sends the input events due before record `index` (roi, tool_points, command), in order.</summary>
            int SendEvents(EasyRegSession session, int next, long index)
            {
                for (; next < events.Count && events[next].BeforeFrame <= index; next++)
                {
                    Message m = events[next].Message;
                    var roi = m as RoiMessage;
                    var tools = m as ToolPoints;
                    var command = m as CommandMessage;
                    if (roi != null)
                    {
                        if (roi.Shape == RoiShape.Sphere) session.SendRoiSphere(roi.Frame, roi.CenterMm.X, roi.CenterMm.Y, roi.CenterMm.Z, roi.RadiusMm);
                        else if (roi.Shape == RoiShape.Box) session.SendRoiBox(roi.Frame, roi.BoxPose, roi.HalfExtentsMm.X, roi.HalfExtentsMm.Y, roi.HalfExtentsMm.Z);
                        else session.ClearRoi(roi.Frame);
                    }
                    else if (tools != null) session.SendToolPoints(tools.Frame, tools.PointsMm);
                    else if (command != null) session.SendCommand(command.Command);
                }
                return next;
            }
        }
    }
}
