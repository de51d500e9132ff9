// The pose a renderer draws at display rate (60 Hz) from POSEs that arrive at ≤ 45 Hz, late by
// the server's latency: the last valid pose extrapolated with its own velocities to "now"
// (docs/protocol.md section 5), over a bounded horizon so a lost stream cannot fling the model away.
// Freshness is judged on this machine's clock (when each POSE arrived), never on the POSE's own
// ticks, which are the headset's clock: a viewer elsewhere or a replay has a different one.
using System;
using System.Diagnostics;

namespace EasyReg.Client
{
    public struct DisplayPose
    {
        /// <summary>A valid POSE has been received (Pose is meaningful).</summary>
        public bool HasPose;
        /// <summary>Pose is T_world_model (else T_camera_model).</summary>
        public bool IsWorld;
        /// <summary>The pose to draw, right-handed mm (convert with UnityPose).</summary>
        public RigidPose Pose;
        /// <summary>
        /// The age the pose was extrapolated by before the clamp, s: now − its capture time when
        /// SharedClock, else now − its arrival (negative if "now" is behind it).
        /// </summary>
        public double AgeS;
        /// <summary>now − the held pose's local arrival, s: what Stale is judged on.</summary>
        public double ArrivalAgeS;
        /// <summary>
        /// The POSE's host ticks were within ±10 s of "now", so taken as this machine's clock (an app
        /// on the headset itself) and extrapolated from the capture time; false: from the arrival.
        /// </summary>
        public bool SharedClock;
        /// <summary>
        /// The newest valid POSE arrived more than StaleAfterS ago, or the newest POSE was not
        /// TRACKING (LOST/SEARCHING): grey it out or hide it.
        /// </summary>
        public bool Stale;
        /// <summary>The velocities moved the pose (VelocityValid and dt &gt; 0).</summary>
        public bool Extrapolated;
        /// <summary>State of the newest POSE received.</summary>
        public TrackingState State;
        public ulong FrameSequence;
    }

    /// <summary>Not thread-safe: feed and query it from one thread (the render thread).</summary>
    public sealed class DisplayPosePredictor
    {
        /// <summary>Extrapolation horizon, s: beyond it the pose is held where the horizon put it.</summary>
        public double MaxExtrapolationS = 0.1;
        /// <summary>A pose that arrived longer ago than this is Stale, s.</summary>
        public double StaleAfterS = 0.25;

        /// <summary>POSE ticks this close to "now" are taken as this machine's clock (±10 s).</summary>
        const double SharedClockWindowTicks = 10 * 1e7;
        /// <summary>A POSE this much older than the newest one is a new session or clock, not a late one (1 s).</summary>
        const double RestartBackwardsTicks = 1e7;

        bool hasPose, isWorld, velocityValid, haveAny, lastValid;
        RigidPose pose;
        long poseTicks, poseArrival, newestTicks;
        ulong poseSequence;
        Vec3d linearMmS, angularRadS;
        TrackingState lastState = TrackingState.Searching;

        public bool HasPose { get { return hasPose; } }
        public TrackingState LastState { get { return lastState; } }

        /// <summary>Takes a POSE as arriving now (NowHostTicks(), the clock Predict is given).</summary>
        public bool Add(PoseMessage m) { return Add(m, NowHostTicks()); }

        /// <summary>
        /// Takes a POSE that arrived at localArrivalHostTicks (this machine's host-tick clock). False
        /// if it was ignored as out of order: up to 1 s older (HostTicks) than one already taken —
        /// POSEs are matched on their frame's time, not on arrival order. A POSE more than 1 s older
        /// is a new session or another clock (a replay restarting): the predictor starts over.
        /// </summary>
        public bool Add(PoseMessage m, long localArrivalHostTicks)
        {
            if (m == null) throw new ArgumentNullException("m");
            if (haveAny && m.HostTicks < newestTicks)
            {
                // In double: ticks from another clock may be far enough apart to overflow a long.
                if ((double)newestTicks - m.HostTicks <= RestartBackwardsTicks) return false;
                Reset();
            }
            haveAny = true;
            newestTicks = m.HostTicks;
            lastState = m.State;
            lastValid = m.PoseValid;
            if (!m.PoseValid) return true;   // keep the last good pose for display, marked Stale
            hasPose = true;
            isWorld = m.WorldPose;
            pose = isWorld ? m.WorldModel : m.CameraModel;
            poseTicks = m.HostTicks;
            poseArrival = localArrivalHostTicks;
            poseSequence = m.FrameSequence;
            velocityValid = m.VelocityValid;
            linearMmS = velocityValid ? m.LinearVelocityMmS : Vec3d.Zero;
            angularRadS = velocityValid ? m.AngularVelocityDegS * (Math.PI / 180.0) : Vec3d.Zero;
            return true;
        }

        /// <summary>The pose at hostTicks, this machine's host-tick clock (NowHostTicks(), plus any look-ahead).</summary>
        public DisplayPose Predict(long hostTicks)
        {
            var d = new DisplayPose { State = lastState, HasPose = hasPose, Stale = true };
            if (!hasPose) return d;
            d.IsWorld = isWorld;
            d.FrameSequence = poseSequence;
            d.ArrivalAgeS = (hostTicks - poseArrival) / 1e7;
            d.Stale = d.ArrivalAgeS > StaleAfterS || !lastValid || lastState != TrackingState.Tracking;
            // Same clock: extrapolate from the capture, which includes the server's latency. Another
            // clock (a viewer on a PC, a replay's recorded ticks): the capture time cannot be placed
            // on ours, so extrapolate by the age since arrival, which at least moves with "now".
            d.SharedClock = Math.Abs((double)hostTicks - poseTicks) <= SharedClockWindowTicks;
            d.AgeS = d.SharedClock ? (hostTicks - poseTicks) / 1e7 : d.ArrivalAgeS;
            double dt = Math.Max(0.0, Math.Min(MaxExtrapolationS, d.AgeS));
            if (!velocityValid || dt <= 0)
            {
                d.Pose = pose;
                return d;
            }
            // ω is a rotation-vector rate in the reference frame, so the increment is applied on the
            // left: R(t) = Exp(ω·dt)·R0; the translation (the model origin) moves with v.
            RigidPose step = RigidPose.FromRotationVector(angularRadS * dt, Vec3d.Zero);
            RigidPose rotated = step * RigidPose.FromRotation(pose.Rotation(), Vec3d.Zero);
            d.Pose = RigidPose.FromRotation(rotated.Rotation(), pose.Translation + linearMmS * dt);
            d.Extrapolated = true;
            return d;
        }

        public void Reset()
        {
            hasPose = isWorld = velocityValid = haveAny = lastValid = false;
            pose = RigidPose.Identity;
            poseTicks = poseArrival = newestTicks = 0;
            poseSequence = 0;
            linearMmS = angularRadS = Vec3d.Zero;
            lastState = TrackingState.Searching;
        }

        /// <summary>
        /// Research Mode's host clock (QueryPerformanceCounter in 100 ns, protocol.md section 5):
        /// Stopwatch ticks · 10⁷ / Frequency, split so the product cannot overflow.
        /// </summary>
        public static long NowHostTicks()
        {
            return StopwatchToHostTicks(Stopwatch.GetTimestamp(), Stopwatch.Frequency);
        }

        public static long StopwatchToHostTicks(long timestamp, long frequency)
        {
            long whole = timestamp / frequency, rest = timestamp % frequency;
            return whole * 10000000L + rest * 10000000L / frequency;
        }
    }
}
