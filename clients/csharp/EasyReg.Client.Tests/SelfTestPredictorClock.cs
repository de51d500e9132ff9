// DisplayPosePredictor across clocks: staleness by local arrival, extrapolation from the capture
// when the POSE's ticks are this machine's clock (±10 s) and from the arrival otherwise, and a
// POSE more than 1 s older starting over (a new session, a replay looping) rather than ignored.
using System;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        /// <summary>Independently of the library: [Rodrigues(ω·dt)·R0 | t0 + v·dt].</summary>
        static RigidPose ConstantVelocity(RigidPose P0, Vec3d vMmS, Vec3d wDegS, double dt)
        {
            return RigidPose.FromRotation(MatMul(Rodrigues(wDegS * (Math.PI / 180 * dt)), P0.Rotation()), P0.Translation + vMmS * dt);
        }

        static void PredictorClockChecks()
        {
            var rng = new Random(12);
            RigidPose P0 = RandomPose(rng), P1 = RandomPose(rng);
            var v = new Vec3d(-80, 40, 10);
            var w = new Vec3d(-20, 60, 15);
            const long L0 = T0;   // this machine's clock when the POSE arrives

            // Same clock, 40 ms of latency: extrapolated from the capture, stale by the arrival.
            var p = new DisplayPosePredictor();
            p.Add(TrackingPose(L0 - Ticks(0.04), P0, v, w), L0);
            DisplayPose d = p.Predict(L0 + Ticks(0.02));
            NearPose("predictor shared clock: extrapolated from the capture (dt 0.06 s)", d.Pose, ConstantVelocity(P0, v, w, 0.06), 1e-9);
            Check("predictor shared clock: AgeS from the capture, ArrivalAgeS from the arrival",
                  d.SharedClock && Math.Abs(d.AgeS - 0.06) < 1e-9 && Math.Abs(d.ArrivalAgeS - 0.02) < 1e-9, "age " + F(d.AgeS) + ", arrival age " + F(d.ArrivalAgeS));
            Check("predictor stale by arrival: captured 0.28 s ago, arrived 0.24 s ago: not stale", !p.Predict(L0 + Ticks(0.24)).Stale);
            Check("predictor stale by arrival: arrived 0.26 s ago: stale", p.Predict(L0 + Ticks(0.26)).Stale);

            // Another clock (a viewer on a PC, a replay's recorded ticks), an hour ahead or behind:
            // extrapolated by the age since arrival, stale by it too.
            foreach (double offsetS in new[] { 3600.0, -3600.0 })
            {
                var q = new DisplayPosePredictor();
                q.Add(TrackingPose(L0 + Ticks(offsetS), P0, v, w), L0);
                d = q.Predict(L0 + Ticks(0.05));
                string clock = "predictor POSE clock " + (offsetS > 0 ? "1 h ahead" : "1 h behind") + ": ";
                NearPose(clock + "extrapolated by the 0.05 s since arrival", d.Pose, ConstantVelocity(P0, v, w, 0.05), 1e-9);
                Check(clock + "not shared, not stale, AgeS 0.05", !d.SharedClock && !d.Stale && d.Extrapolated && Math.Abs(d.AgeS - 0.05) < 1e-9, "age " + F(d.AgeS));
                Check(clock + "stale 0.3 s after arrival", q.Predict(L0 + Ticks(0.3)).Stale);
            }

            // The ±10 s window: 9.5 s off is the same clock (held at the horizon), 10.5 s is another.
            var near = new DisplayPosePredictor();
            near.Add(TrackingPose(L0 - Ticks(9.5), P0, v, w), L0);
            d = near.Predict(L0 + Ticks(0.05));
            Check("predictor ticks 9.5 s behind: shared clock, clamped at 0.1 s", d.SharedClock && Math.Abs(d.AgeS - 9.55) < 1e-9);
            NearPose("predictor ticks 9.5 s behind: pose at the horizon", d.Pose, ConstantVelocity(P0, v, w, 0.1), 1e-9);
            var far = new DisplayPosePredictor();
            far.Add(TrackingPose(L0 - Ticks(10.5), P0, v, w), L0);
            d = far.Predict(L0 + Ticks(0.05));
            Check("predictor ticks 10.5 s behind: another clock, age since arrival", !d.SharedClock && Math.Abs(d.AgeS - 0.05) < 1e-9);

            // Add(m) stamps the arrival with NowHostTicks(), whatever the POSE's clock says.
            var live = new DisplayPosePredictor();
            live.Add(TrackingPose(DisplayPosePredictor.NowHostTicks() - Ticks(3600), P0, v, w));
            d = live.Predict(DisplayPosePredictor.NowHostTicks());
            Check("predictor Add(m) stamps the local arrival: fresh though its ticks are an hour old",
                  !d.Stale && !d.SharedClock && d.ArrivalAgeS >= 0 && d.ArrivalAgeS < 0.25, "arrival age " + F(d.ArrivalAgeS));

            // Backwards: up to 1 s is out of order (ignored); more is a new session (start over).
            var r = new DisplayPosePredictor();
            r.Add(TrackingPose(L0, P0, v, w), L0);
            Check("predictor POSE 0.9 s older: ignored as out of order", !r.Add(TrackingPose(L0 - Ticks(0.9), P1, Vec3d.Zero, Vec3d.Zero), L0 + Ticks(0.01)));
            PoseMessage restart = TrackingPose(L0 - Ticks(2), P1, Vec3d.Zero, Vec3d.Zero);
            bool taken = r.Add(restart, L0 + Ticks(0.02));
            d = r.Predict(L0 + Ticks(0.03));
            Check("predictor POSE 2 s older: taken (a new session or clock)", taken && d.FrameSequence == restart.FrameSequence);
            NearPose("predictor POSE 2 s older: its pose is the one held", d.Pose, P1, 0);
            Check("predictor after the restart: 0.5 s older than the new POSE is out of order", !r.Add(TrackingPose(L0 - Ticks(2.5), P0, v, w), L0 + Ticks(0.04)));
            r.Add(new PoseMessage { HostTicks = L0 - Ticks(60), State = TrackingState.Searching, Flags = PoseFlags.None }, L0 + Ticks(0.05));
            d = r.Predict(L0 + Ticks(0.06));
            Check("predictor restart on a SEARCHING POSE: the old session's pose is dropped", !d.HasPose && d.Stale && d.State == TrackingState.Searching);

            // Ticks at the ends of the range (a broken or foreign clock) neither overflow nor throw.
            var ends = new DisplayPosePredictor();
            ends.Add(TrackingPose(long.MaxValue - 5, P0, v, w), L0);
            bool restarted = ends.Add(TrackingPose(long.MinValue + 5, P1, v, w), L0 + Ticks(0.01));
            d = ends.Predict(L0 + Ticks(0.02));
            Check("predictor ticks from long.MaxValue to long.MinValue: a restart, another clock, 0.01 s since arrival",
                  restarted && !d.SharedClock && !d.Stale && Math.Abs(d.AgeS - 0.01) < 1e-9 && d.Pose.IsFinite);
        }
    }
}
