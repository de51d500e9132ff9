// `selftest`: one line per check, PASS or FAIL, then "N passed, N failed"; exit 1 on any FAIL.
// The checks live in SelfTest*.cs by topic.
using System;
using System.Globalization;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        static int passed, failed;

        public static int Run()
        {
            Group("unity", UnityChecks);
            Group("predictor", PredictorChecks);
            Group("predictor clock", PredictorClockChecks);
            Group("codec", CodecChecks);
            Group("json", JsonChecks);
            Group("files", FileChecks);
            Group("session", SessionChecks);
            Console.Out.WriteLine(passed + " passed, " + failed + " failed");
            if (failed > 0) Console.Out.WriteLine("SELFTEST FAILED");
            return failed == 0 ? 0 : 1;
        }

        static void Group(string name, Action checks)
        {
            try { checks(); }
            catch (Exception e) { Fail(name + ": threw " + e); }
        }

        static void Check(string name, bool ok, string detail = "")
        {
            if (ok) { passed++; Console.Out.WriteLine("PASS " + name); }
            else Fail(name + (detail.Length > 0 ? ": " + detail : ""));
        }

        static void Fail(string what)
        {
            failed++;
            Console.Out.WriteLine("FAIL " + what + "   <<<<<<<<<<");
        }

        static void Near(string name, double actual, double expected, double tol)
        {
            Check(name, Math.Abs(actual - expected) <= tol, "got " + F(actual) + ", expected " + F(expected));
        }

        static void NearVec(string name, Vec3d actual, Vec3d expected, double tol)
        {
            Check(name, (actual - expected).Length <= tol, "got " + actual + ", expected " + expected);
        }

        static void NearArray(string name, double[] actual, double[] expected, double tol)
        {
            double worst = 0;
            if (actual.Length != expected.Length) { Check(name, false, "length " + actual.Length + " vs " + expected.Length); return; }
            for (int i = 0; i < actual.Length; i++) worst = Math.Max(worst, Math.Abs(actual[i] - expected[i]));
            Check(name, worst <= tol, "largest difference " + F(worst) + ": got [" + Join(actual) + "], expected [" + Join(expected) + "]");
        }

        static void NearPose(string name, RigidPose actual, RigidPose expected, double tol)
        {
            NearArray(name, actual.ToWireRows(), expected.ToWireRows(), tol);
        }

        /// <summary>q and −q are the same rotation.</summary>
        static void NearQuat(string name, Quatd actual, Quatd expected, double tol)
        {
            double same = Math.Max(Math.Max(Math.Abs(actual.X - expected.X), Math.Abs(actual.Y - expected.Y)), Math.Max(Math.Abs(actual.Z - expected.Z), Math.Abs(actual.W - expected.W)));
            double flip = Math.Max(Math.Max(Math.Abs(actual.X + expected.X), Math.Abs(actual.Y + expected.Y)), Math.Max(Math.Abs(actual.Z + expected.Z), Math.Abs(actual.W + expected.W)));
            Check(name, Math.Min(same, flip) <= tol, "got " + actual + ", expected " + expected);
        }

        static void Throws<T>(string name, Action a) where T : Exception
        {
            try { a(); Check(name, false, "no exception"); }
            catch (T) { Check(name, true); }
            catch (Exception e) { Check(name, false, "threw " + e.GetType().Name + ": " + e.Message); }
        }

        static string F(double v) { return v.ToString("R", CultureInfo.InvariantCulture); }

        static string Join(double[] a)
        {
            var s = new string[a.Length];
            for (int i = 0; i < a.Length; i++) s[i] = a[i].ToString("G6", CultureInfo.InvariantCulture);
            return string.Join(" ", s);
        }

        /// <summary>Rotation matrix by Rodrigues' formula, independent of the library's quaternion path.</summary>
        static double[] Rodrigues(Vec3d rotvecRad)
        {
            double a = rotvecRad.Length;
            if (a == 0) return new double[] { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
            Vec3d k = rotvecRad * (1 / a);
            double c = Math.Cos(a), s = Math.Sin(a), v = 1 - c;
            return new[]
            {
                c + k.X * k.X * v, k.X * k.Y * v - k.Z * s, k.X * k.Z * v + k.Y * s,
                k.Y * k.X * v + k.Z * s, c + k.Y * k.Y * v, k.Y * k.Z * v - k.X * s,
                k.Z * k.X * v - k.Y * s, k.Z * k.Y * v + k.X * s, c + k.Z * k.Z * v,
            };
        }

        static double[] MatMul(double[] a, double[] b)
        {
            var r = new double[9];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
            return r;
        }

        static double[] Diag(Vec3d s) { return new double[] { s.X, 0, 0, 0, s.Y, 0, 0, 0, s.Z }; }

        static RigidPose RandomPose(Random rng)
        {
            var axis = new Vec3d(rng.NextDouble() - 0.5, rng.NextDouble() - 0.5, rng.NextDouble() - 0.5);
            return RigidPose.FromRotationVector(axis.Normalized() * (rng.NextDouble() * Math.PI),
                                                new Vec3d(rng.NextDouble() * 400 - 200, rng.NextDouble() * 400 - 200, rng.NextDouble() * 800));
        }
    }
}
