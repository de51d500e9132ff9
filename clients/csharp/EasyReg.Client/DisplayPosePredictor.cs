// The pose a renderer draws at display rate (60 Hz) from POSEs that arrive at ≤ 45 Hz, late by
// the server's latency: the last valid pose extrapolated with its own velocities to "now"
// (docs/protocol.md section 5), over a bounded horizon so a lost stream cannot fling the model away.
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
        /// <summary>now − the held pose's capture time, s (negative if "now" is behind it).</summary>
        public double AgeS;
        /// <summary>Too old, or the newest POSE was not a valid pose (LOST/SEARCHING): grey it out or hide it.</summary>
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
        /// <summary>A pose older than this is Stale, s.</summary>
        public double StaleAfterS = 0.25;

        bool hasPose, isWorld, velocityValid, haveAny, lastValid;
        RigidPose pose;
        long poseTicks, newestTicks;
        ulong poseSequence;
        Vec3d linearMmS, angularRadS;
        TrackingState lastState = TrackingState.Searching;

        public bool HasPose { get { return hasPose; } }
        public TrackingState LastState { get { return lastState; } }

        /// <summary>
        /// Takes a POSE; false if it was ignored because it is older (HostTicks) than one already
        /// taken — POSEs are matched on their frame's time, not on arrival order.
        /// </summary>
        public bool Add(PoseMessage m)
        {
            if (m == null) throw new ArgumentNullException("m");
            if (haveAny && m.HostTicks < newestTicks) return false;
            haveAny = true;
            newestTicks = m.HostTicks;
            lastState = m.State;
            lastValid = m.PoseValid;
            if (!m.PoseValid) return true;   // keep the last good pose for display, marked Stale
            hasPose = true;
            isWorld = m.WorldPose;
            pose = isWorld ? m.WorldModel : m.CameraModel;
            poseTicks = m.HostTicks;
            poseSequence = m.FrameSequence;
            velocityValid = m.VelocityValid;
            linearMmS = velocityValid ? m.LinearVelocityMmS : Vec3d.Zero;
            angularRadS = velocityValid ? m.AngularVelocityDegS * (Math.PI / 180.0) : Vec3d.Zero;
            return true;
        }

        public DisplayPose Predict(long hostTicks)
        {
            var d = new DisplayPose { State = lastState, HasPose = hasPose, Stale = true };
            if (!hasPose) return d;
            d.IsWorld = isWorld;
            d.FrameSequence = poseSequence;
            d.AgeS = (hostTicks - poseTicks) / 1e7;
            d.Stale = d.AgeS > StaleAfterS || !lastValid || lastState != TrackingState.Tracking;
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
            poseTicks = newestTicks = 0;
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
