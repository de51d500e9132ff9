// Console test program for the EasyREG C# client library: a self test, and the network modes
// the C++ integration tests drive (stream as a headset, viewer, connect).
using System;
using System.Globalization;
using System.Threading;

namespace EasyReg.Client.Tests
{
    public static class Program
    {
        const string Usage =
            "usage: EasyReg.Client.Tests.exe MODE [options]\n" +
            "  selftest\n" +
            "  stream --host H --port P --recording REC [--events EVENTS.jsonl] [--token T] [--no-camera]\n" +
            "         [--as-fast-as-possible] --poses OUT.jsonl [--display OUT.jsonl] [--display-hz 60] [--linger-s 3]\n" +
            "  viewer --host H --port P [--token T] --out OUT.jsonl [--seconds S] [--command-at-pose N:CMD ...]\n" +
            "         (CMD: register, reset, pause, resume)\n" +
            "  connect --host H --port P [--token T] [--role headset|viewer] [--seconds S] [--reconnect]\n" +
            "exit code: 0 success, 1 failure, 2 usage error";

        public static int Main(string[] argv)
        {
            Thread.CurrentThread.CurrentCulture = CultureInfo.InvariantCulture;
            if (argv.Length == 0 || argv[0] == "-h" || argv[0] == "--help")
            {
                Console.Error.WriteLine(Usage);
                return argv.Length == 0 ? 2 : 0;
            }
            try
            {
                var args = new Args(argv, 1);
                switch (argv[0])
                {
                    case "selftest": args.Finish(); return SelfTest.Run();
                    case "stream": return StreamMode.Run(args);
                    case "viewer": return ViewerMode.Run(args);
                    case "connect": return ConnectMode.Run(args);
                }
                Console.Error.WriteLine("unknown mode '" + argv[0] + "'\n" + Usage);
                return 2;
            }
            catch (UsageException e)
            {
                Console.Error.WriteLine("error: " + e.Message + "\n" + Usage);
                return 2;
            }
            catch (Exception e)
            {
                Console.Error.WriteLine("error: " + e.Message);
                return 1;
            }
        }
    }
}
