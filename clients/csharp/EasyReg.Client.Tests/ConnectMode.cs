// `connect`: prints every library event as one flushed line — for tests of refusals and
// shutdowns (wrong token, busy, server stopping) — and exits after --seconds, or at the first
// disconnect that will not reconnect.
using System;
using System.Diagnostics;
using System.Globalization;
using System.Threading;

namespace EasyReg.Client.Tests
{
    public static class ConnectMode
    {
        public static int Run(Args args)
        {
            string host = args.Require("--host");
            int port = args.Port("--port");
            string token = args.Get("--token", "");
            string role = args.Get("--role", "headset");
            double seconds = args.Number("--seconds", double.PositiveInfinity);
            bool reconnect = args.Flag("--reconnect");
            args.Finish();
            if (role != "headset" && role != "viewer") throw new UsageException("--role must be headset or viewer");
            if (!(seconds > 0)) throw new UsageException("--seconds must be > 0");

            bool welcomed = false, finished = false;
            using (var session = new EasyRegSession(new SessionOptions
            {
                Host = host, Port = port, Token = token,
                Role = role == "viewer" ? SessionRole.Viewer : SessionRole.Headset,
                Device = "EasyReg.Client.Tests", App = "EasyReg.Client.Tests connect",
                Reconnect = reconnect, DeliverOnCallerThread = true,
            }))
            {
                session.Welcomed += w => { welcomed = true; Say("welcome " + w.ServerName); };
                session.ErrorReceived += e => Say("error " + e.CodeName + " " + e.Text);
                session.Disconnected += d =>
                {
                    Say("disconnected " + (d.WillReconnect ? "true" : "false") + " " + d.Reason);
                    if (!d.WillReconnect) finished = true;
                };
                session.PoseReceived += m => Say("pose " + m.FrameSequence.ToString(CultureInfo.InvariantCulture));
                session.StatusReceived += m => Say("status " + (m.Event ?? "?") + " " + (m.State ?? "?"));
                session.PongReceived += (p, rtt) => Say("pong " + rtt.ToString("F3", CultureInfo.InvariantCulture));
                session.Start();
                var wall = Stopwatch.StartNew();
                while (!finished && wall.Elapsed.TotalSeconds < seconds)
                {
                    session.Poll();
                    Thread.Sleep(5);
                }
                session.Poll();
            }
            return welcomed ? 0 : 1;
        }

        static void Say(string line)
        {
            Console.Out.WriteLine(line);
            Console.Out.Flush();
        }
    }
}
