// Right-handed mm poses → Unity's left-handed metres (docs/protocol.md section 6).
// A right-handed frame A is shown in Unity as p_unity = 0.001·S_A·p_A, with S_A a single-axis
// flip. Then T_AB = [R | t] becomes R_u = S_A·R·S_B, t_u = 0.001·S_A·t. With exactly one flip
// on each side det(R_u) = (−1)·1·(−1) = +1, so R_u is a rotation and has a quaternion; any
// other combination is a reflection, which no Unity Quaternion can hold.
using System;

namespace EasyReg.Client
{
    /// <summary>The one axis a right-handed frame negates to become Unity's left-handed frame.</summary>
    public enum Flip { X, Y, Z }

    /// <summary>The flips of the frames EasyREG poses involve.</summary>
    public static class Frames
    {
        /// <summary>AHAT camera (x right, y down, z forward) → Unity (y up): y flip.</summary>
        public const Flip AhatCamera = Flip.Y;
        /// <summary>Windows Perception SpatialCoordinateSystem (x right, y up, z backward): z flip.</summary>
        public const Flip WindowsPerception = Flip.Z;
        /// <summary>A mesh importer that negates x (Unity's usual behaviour; check one vertex).</summary>
        public const Flip XNegatingImporter = Flip.X;
    }

    /// <summary>A Unity position (metres) and rotation (x, y, z, w, Unity's Quaternion order).</summary>
    public struct UnityTransform
    {
        public Vec3d PositionM;
        public Quatd Rotation;
        /// <summary>R_u row-major, as the quaternion's standard matrix (what Unity's Matrix4x4.Rotate builds).</summary>
        public double[] RotationMatrix;
    }

    public static class UnityPose
    {
        public static Vec3d Signs(Flip flip)
        {
            switch (flip)
            {
                case Flip.X: return new Vec3d(-1, 1, 1);
                case Flip.Y: return new Vec3d(1, -1, 1);
                case Flip.Z: return new Vec3d(1, 1, -1);
            }
            throw new ArgumentException("unknown flip " + flip);
        }

        /// <summary>A diagonal of ±1 with exactly one −1 (the only flips that keep R_u a rotation).</summary>
        public static Flip ToFlip(Vec3d signs)
        {
            int negatives = 0, which = -1;
            for (int i = 0; i < 3; i++)
            {
                double s = signs[i];
                if (s == -1.0) { negatives++; which = i; }
                else if (s != 1.0) throw new ArgumentException("axis flip entries must be +1 or -1, got " + signs);
            }
            if (negatives != 1)
                throw new ArgumentException("an axis flip must negate exactly one axis (got " + signs + "): otherwise the Unity rotation is a reflection");
            return (Flip)which;
        }

        /// <summary>T_AB (right-handed, mm) as a Unity pose of B in A's Unity frame.</summary>
        public static UnityTransform Convert(RigidPose T_AB, Flip flipA, Flip flipB)
        {
            Vec3d a = Signs(flipA), b = Signs(flipB);
            double[] r = T_AB.Rotation();
            var ru = new double[9];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    ru[3 * i + j] = a[i] * r[3 * i + j] * b[j];
            return new UnityTransform
            {
                PositionM = 0.001 * Vec3d.Scale(a, T_AB.Translation),
                Rotation = Quatd.FromRotationMatrix(ru),
                RotationMatrix = ru,
            };
        }

        /// <summary>As Convert(T, Flip, Flip), with the flips as sign vectors (validated: exactly one −1 each).</summary>
        public static UnityTransform Convert(RigidPose T_AB, Vec3d signsA, Vec3d signsB)
        {
            return Convert(T_AB, ToFlip(signsA), ToFlip(signsB));
        }

        /// <summary>
        /// POSE velocities (reference frame A: mm/s, deg/s) in Unity: v_u = 0.001·S_A·v (m/s) and
        /// ω_u = −S_A·ω (deg/s): ω is an axial vector, so the reflection negates it once more.
        /// ω_u is the rotation-vector rate in Unity coordinates, i.e. what Quaternion.AngleAxis(|ω_u|·dt, ω_u)
        /// needs, left-multiplied onto the rotation.
        /// </summary>
        public static void ConvertVelocity(Vec3d linearMmS, Vec3d angularDegS, Flip flipA, out Vec3d linearMS, out Vec3d angularDegSUnity)
        {
            Vec3d a = Signs(flipA);
            linearMS = 0.001 * Vec3d.Scale(a, linearMmS);
            angularDegSUnity = -Vec3d.Scale(a, angularDegS);
        }
    }
}
