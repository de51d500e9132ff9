// DisplayPosePredictor: exact constant-velocity extrapolation within the horizon, the clamp, Stale,
// on one shared clock (SelfTestPredictorClock.cs: other clocks, arrival times, restarts).
using System;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        const long T0 = 1234567890123L;   // host ticks of the held pose (100 ns)

        static PoseMessage TrackingPose(long ticks, RigidPose T_world_model, Vec3d vMmS, Vec3d wDegS, bool world = true, bool velocity = true)
        {
            var flags = PoseFlags.PoseValid | (world ? PoseFlags.WorldPose : 0) | (velocity ? PoseFlags.VelocityValid : 0);
            return new PoseMessage
            {
                FrameSequence = (ulong)(ticks / 1000), HostTicks = ticks, State = TrackingState.Tracking, Flags = flags,
                CameraModel = world ? RigidPose.Identity : T_world_model, WorldModel = world ? T_world_model : RigidPose.Identity,
                LinearVelocityMmS = vMmS, AngularVelocityDegS = wDegS,
            };
        }

        static long Ticks(double s) { return (long)Math.Round(s * 1e7); }

        /// <summary>As on the headset with no latency: arrived at its capture time, on the same clock.</summary>
        static bool AddShared(DisplayPosePredictor p, PoseMessage m) { return p.Add(m, m.HostTicks); }

        static void PredictorChecks()
        {
            var rng = new Random(11);
            RigidPose P0 = RandomPose(rng);
            var v = new Vec3d(100, -50, 20);      // mm/s
            var w = new Vec3d(30, -20, 90);       // deg/s, about a skew axis
            var p = new DisplayPosePredictor();

            DisplayPose d = p.Predict(T0);
            Check("predictor before any POSE: no pose, stale", !d.HasPose && d.Stale);

            AddShared(p, TrackingPose(T0, P0, v, w));
            foreach (double dt in new[] { 0.0, 0.016, 0.05, 0.1 })
            {
                d = p.Predict(T0 + Ticks(dt));
                // Expected, independently: R = Rodrigues(ω·dt)·R0, t = t0 + v·dt.
                double[] R = MatMul(Rodrigues(w * (Math.PI / 180 * dt)), P0.Rotation());
                var expected = RigidPose.FromRotation(R, P0.Translation + v * dt);
                NearPose("predictor constant velocity, dt " + dt + " s: exact", d.Pose, expected, 1e-9);
                Check("predictor dt " + dt + " s: world, shared clock, not stale, age " + dt, d.IsWorld && d.SharedClock && !d.Stale && Math.Abs(d.AgeS - dt) < 1e-9 && d.Extrapolated == (dt > 0));
            }

            // Pure rotation: a constant ω for 0.1 s turns by |ω|·0.1 exactly.
            var spin = new DisplayPosePredictor();
            AddShared(spin, TrackingPose(T0, P0, Vec3d.Zero, new Vec3d(0, 0, 90)));
            d = spin.Predict(T0 + Ticks(0.1));
            Near("predictor constant angular velocity: 90 deg/s for 0.1 s turns 9 deg", RigidPose.RotationAngleBetween(P0, d.Pose) * 180 / Math.PI, 9.0, 1e-9);
            NearVec("predictor constant angular velocity: translation held", d.Pose.Translation, P0.Translation, 1e-12);

            // Beyond the horizon the pose is held where the horizon put it (0.1 s), not extrapolated further.
            DisplayPose atHorizon = p.Predict(T0 + Ticks(0.1));
            d = p.Predict(T0 + Ticks(0.2));
            NearPose("predictor clamps at 0.1 s: pose at 0.2 s = pose at 0.1 s", d.Pose, atHorizon.Pose, 0);
            Check("predictor 0.2 s old: not stale yet (StaleAfterS 0.25)", !d.Stale && Math.Abs(d.AgeS - 0.2) < 1e-9);
            Check("predictor 0.24 s old: not stale", !p.Predict(T0 + Ticks(0.24)).Stale);
            d = p.Predict(T0 + Ticks(0.26));
            Check("predictor 0.26 s old: stale", d.Stale && d.HasPose);
            d = p.Predict(T0 - Ticks(0.01));
            NearPose("predictor 'now' before the pose: dt clamped to 0", d.Pose, P0, 0);
            Check("predictor 'now' before the pose: not extrapolated, age negative", !d.Extrapolated && d.AgeS < 0);

            // Out of order: an older POSE is ignored.
            bool taken = AddShared(p, TrackingPose(T0 - Ticks(0.02), RigidPose.Identity, Vec3d.Zero, Vec3d.Zero));
            NearPose("predictor out-of-order POSE ignored", p.Predict(T0).Pose, P0, 0);
            Check("predictor out-of-order Add returns false", !taken);

            // A LOST POSE: stale at once, the last good pose stays available.
            AddShared(p, new PoseMessage { HostTicks = T0 + Ticks(0.03), State = TrackingState.Lost, Reason = PoseReason.HighRmse, Flags = PoseFlags.None });
            d = p.Predict(T0 + Ticks(0.04));
            Check("predictor LOST POSE: stale immediately, state LOST", d.Stale && d.State == TrackingState.Lost);
            Check("predictor LOST POSE: last good pose kept", d.HasPose && (d.Pose.Translation - (P0.Translation + v * 0.04)).Length < 1e-9);
            // A new valid POSE clears it.
            RigidPose P1 = RandomPose(rng);
            AddShared(p, TrackingPose(T0 + Ticks(0.05), P1, Vec3d.Zero, Vec3d.Zero));
            d = p.Predict(T0 + Ticks(0.06));
            Check("predictor TRACKING again: not stale", !d.Stale && d.State == TrackingState.Tracking);
            NearPose("predictor zero velocity: pose held", d.Pose, P1, 0);

            // SEARCHING (reset): stale.
            AddShared(p, new PoseMessage { HostTicks = T0 + Ticks(0.07), State = TrackingState.Searching, Flags = PoseFlags.None });
            Check("predictor SEARCHING POSE: stale", p.Predict(T0 + Ticks(0.071)).Stale);

            // Camera-referenced pose, velocity not valid: T_camera_model, not extrapolated.
            var cam = new DisplayPosePredictor();
            AddShared(cam, TrackingPose(T0, P0, v, w, world: false, velocity: false));
            d = cam.Predict(T0 + Ticks(0.05));
            Check("predictor camera pose: IsWorld false", !d.IsWorld && !d.Extrapolated);
            NearPose("predictor camera pose without VelocityValid: held", d.Pose, P0, 0);

            cam.Reset();
            Check("predictor Reset: no pose", !cam.Predict(T0).HasPose && !cam.HasPose);

            // Host clock: Stopwatch ticks · 10⁷ / f without overflow (a naive product overflows here).
            long ts = long.MaxValue / 3, f = 1000000000;
            long expectedTicks = (long)decimal.Truncate((decimal)ts * 10000000m / f);
            Check("predictor StopwatchToHostTicks no overflow", DisplayPosePredictor.StopwatchToHostTicks(ts, f) == expectedTicks);
            long a = DisplayPosePredictor.NowHostTicks();
            System.Threading.Thread.Sleep(20);
            long b = DisplayPosePredictor.NowHostTicks();
            Check("predictor NowHostTicks advances ~20 ms", b - a >= Ticks(0.015) && b - a < Ticks(1.0), "advanced " + (b - a) + " ticks");
        }
    }
}
