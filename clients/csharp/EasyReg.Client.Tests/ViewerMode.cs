// `viewer`: a display-only connection. Prints `welcome` when welcomed, writes every POSE and
// STATUS as JSON lines, sends COMMANDs after given POSE counts, runs for --seconds or until the
// server closes, then prints a summary line.
using System;
using System.Collections.Generic;
using System.Diagnostics;
using System.Globalization;
using System.Threading;

namespace EasyReg.Client.Tests
{
    public static class ViewerMode
    {
        public static int Run(Args args)
        {
            string host = args.Require("--host");
            int port = args.Port("--port");
            string token = args.Get("--token", "");
            string outPath = args.Require("--out");
            double seconds = args.Number("--seconds", double.PositiveInfinity);
            var commandsAt = new List<KeyValuePair<long, Command>>();
            foreach (string spec in args.All("--command-at-pose")) commandsAt.Add(ParseCommandAt(spec));
            args.Finish();
            if (!(seconds > 0)) throw new UsageException("--seconds must be > 0");

            bool welcomed = false, closed = false;
            long poses = 0, tracking = 0, statuses = 0, commandsSent = 0;
            var errors = new List<string>();
            var sent = new bool[commandsAt.Count];

            using (var output = new JsonLinesWriter(outPath))
            using (var session = new EasyRegSession(new SessionOptions
            {
                Host = host, Port = port, Token = token, Role = SessionRole.Viewer,
                Device = "EasyReg.Client.Tests", App = "EasyReg.Client.Tests viewer",
                Reconnect = false, DeliverOnCallerThread = true, MaxQueuedEvents = 1 << 20,
            }))
            {
                session.Welcomed += w =>
                {
                    welcomed = true;
                    Console.Out.WriteLine("welcome");
                    Console.Out.Flush();
                };
                session.PoseReceived += m =>
                {
                    poses++;
                    if (m.IsTracking) tracking++;
                    // Another device's clock may stamp these POSEs: this is the local host-tick clock.
                    output.Write(Lines.Pose(m, DisplayPosePredictor.NowHostTicks()));
                    for (int i = 0; i < commandsAt.Count; i++)
                        if (!sent[i] && poses >= commandsAt[i].Key)
                        {
                            sent[i] = true;
                            if (session.SendCommand(commandsAt[i].Value)) commandsSent++;
                            else errors.Add("could not send COMMAND " + Commands.Name(commandsAt[i].Value) + " (not connected)");
                        }
                };
                session.StatusReceived += m => { statuses++; output.Write(Lines.Status(m)); };
                session.ErrorReceived += e => errors.Add(e.CodeName + ": " + e.Text);
                session.Disconnected += d =>
                {
                    if (!d.Error.HasValue && d.Reason != "stopped" && !(welcomed && d.Reason == "the server closed the connection"))
                        errors.Add("disconnected: " + d.Reason);
                    closed = true;
                };
                session.Start();
                var wall = Stopwatch.StartNew();
                while (!closed && wall.Elapsed.TotalSeconds < seconds)
                {
                    session.Poll();
                    Thread.Sleep(5);
                }
                session.Stop();
                session.Poll();
            }

            Console.Out.WriteLine(new JsonLine()
                .Add("welcomed", welcomed)
                .Add("poses", poses)
                .Add("tracking", tracking)
                .Add("statuses", statuses)
                .Add("commands_sent", commandsSent)
                .Add("errors", errors)
                .ToString());
            Console.Out.Flush();
            return welcomed ? 0 : 1;
        }

        static KeyValuePair<long, Command> ParseCommandAt(string spec)
        {
            int colon = spec.IndexOf(':');
            long n;
            Command c;
            if (colon <= 0 || !long.TryParse(spec.Substring(0, colon), NumberStyles.None, CultureInfo.InvariantCulture, out n) || n < 1 ||
                !Commands.TryParse(spec.Substring(colon + 1), out c))
                throw new UsageException("--command-at-pose takes N:CMD with N ≥ 1 and CMD register, reset, pause or resume, not '" + spec + "'");
            return new KeyValuePair<long, Command>(n, c);
        }
    }
}
