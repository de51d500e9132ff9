// A right-handed rigid transform T_AB = [R | t] (maps frame-B points into frame A), rotation
// row-major, translation in mm, double precision. Immutable struct: no hidden aliasing when
// a pose is copied between threads.
using System;
using System.Globalization;
using System.Text;

namespace EasyReg.Client
{
    public struct RigidPose
    {
        public readonly double R00, R01, R02, R10, R11, R12, R20, R21, R22;
        /// <summary>Translation, mm.</summary>
        public readonly double Tx, Ty, Tz;

        public RigidPose(double r00, double r01, double r02, double r10, double r11, double r12,
                         double r20, double r21, double r22, double tx, double ty, double tz)
        {
            R00 = r00; R01 = r01; R02 = r02; R10 = r10; R11 = r11; R12 = r12; R20 = r20; R21 = r21; R22 = r22;
            Tx = tx; Ty = ty; Tz = tz;
        }

        public static readonly RigidPose Identity = new RigidPose(1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0);

        /// <summary>Rotation (row-major 9) and translation (mm).</summary>
        public static RigidPose FromRotation(double[] r, Vec3d translationMm)
        {
            if (r == null || r.Length != 9) throw new ArgumentException("rotation must be 9 numbers, row-major");
            return new RigidPose(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], translationMm.X, translationMm.Y, translationMm.Z);
        }

        public static RigidPose FromTranslation(Vec3d translationMm)
        {
            return new RigidPose(1, 0, 0, 0, 1, 0, 0, 0, 1, translationMm.X, translationMm.Y, translationMm.Z);
        }

        public static RigidPose FromQuaternion(Quatd q, Vec3d translationMm)
        {
            return FromRotation(q.Normalized().ToRotationMatrix(), translationMm);
        }

        /// <summary>The wire and .ereg layout: rows 0-2 of the 4x4 matrix, r00 r01 r02 t0 r10 … t2.</summary>
        public static RigidPose FromWireRows(double[] m, int offset = 0)
        {
            if (m == null || m.Length - offset < 12) throw new ArgumentException("a pose needs 12 numbers (rows 0-2 of the 4x4 matrix)");
            return new RigidPose(m[offset + 0], m[offset + 1], m[offset + 2], m[offset + 4], m[offset + 5], m[offset + 6],
                                 m[offset + 8], m[offset + 9], m[offset + 10], m[offset + 3], m[offset + 7], m[offset + 11]);
        }

        /// <summary>16 numbers (4x4 row-major, bottom row 0 0 0 1) or the top 12, as JSON files store poses.</summary>
        public static RigidPose FromRowMajor(double[] m)
        {
            if (m == null || (m.Length != 16 && m.Length != 12))
                throw new ArgumentException("a pose must be 16 numbers (4x4 row-major) or 12 (rows 0-2)");
            if (m.Length == 16 && (Math.Abs(m[12]) > 1e-9 || Math.Abs(m[13]) > 1e-9 || Math.Abs(m[14]) > 1e-9 || Math.Abs(m[15] - 1) > 1e-9))
                throw new ArgumentException("a 4x4 pose must have bottom row 0 0 0 1");
            return FromWireRows(m, 0);
        }

        public double[] ToWireRows()
        {
            var m = new double[12];
            ToWireRows(m, 0);
            return m;
        }

        public void ToWireRows(double[] m, int offset)
        {
            m[offset + 0] = R00; m[offset + 1] = R01; m[offset + 2] = R02; m[offset + 3] = Tx;
            m[offset + 4] = R10; m[offset + 5] = R11; m[offset + 6] = R12; m[offset + 7] = Ty;
            m[offset + 8] = R20; m[offset + 9] = R21; m[offset + 10] = R22; m[offset + 11] = Tz;
        }

        public double[] ToRowMajor16()
        {
            return new[] { R00, R01, R02, Tx, R10, R11, R12, Ty, R20, R21, R22, Tz, 0, 0, 0, 1.0 };
        }

        /// <summary>Row-major 3x3 rotation.</summary>
        public double[] Rotation() { return new[] { R00, R01, R02, R10, R11, R12, R20, R21, R22 }; }

        public Vec3d Translation { get { return new Vec3d(Tx, Ty, Tz); } }

        /// <summary>Entry (row, col) of the 4x4 matrix, rows 0-3, cols 0-3.</summary>
        public double this[int row, int col]
        {
            get
            {
                if (row == 3) return col == 3 ? 1.0 : 0.0;
                switch (row * 4 + col)
                {
                    case 0: return R00; case 1: return R01; case 2: return R02; case 3: return Tx;
                    case 4: return R10; case 5: return R11; case 6: return R12; case 7: return Ty;
                    case 8: return R20; case 9: return R21; case 10: return R22; case 11: return Tz;
                }
                throw new ArgumentOutOfRangeException("row/col");
            }
        }

        public static RigidPose operator *(RigidPose a, RigidPose b)
        {
            return new RigidPose(
                a.R00 * b.R00 + a.R01 * b.R10 + a.R02 * b.R20, a.R00 * b.R01 + a.R01 * b.R11 + a.R02 * b.R21, a.R00 * b.R02 + a.R01 * b.R12 + a.R02 * b.R22,
                a.R10 * b.R00 + a.R11 * b.R10 + a.R12 * b.R20, a.R10 * b.R01 + a.R11 * b.R11 + a.R12 * b.R21, a.R10 * b.R02 + a.R11 * b.R12 + a.R12 * b.R22,
                a.R20 * b.R00 + a.R21 * b.R10 + a.R22 * b.R20, a.R20 * b.R01 + a.R21 * b.R11 + a.R22 * b.R21, a.R20 * b.R02 + a.R21 * b.R12 + a.R22 * b.R22,
                a.R00 * b.Tx + a.R01 * b.Ty + a.R02 * b.Tz + a.Tx,
                a.R10 * b.Tx + a.R11 * b.Ty + a.R12 * b.Tz + a.Ty,
                a.R20 * b.Tx + a.R21 * b.Ty + a.R22 * b.Tz + a.Tz);
        }

        /// <summary>T_BA from T_AB, assuming R is a rotation (transpose, not a general inverse).</summary>
        public RigidPose Inverse()
        {
            return new RigidPose(R00, R10, R20, R01, R11, R21, R02, R12, R22,
                                 -(R00 * Tx + R10 * Ty + R20 * Tz),
                                 -(R01 * Tx + R11 * Ty + R21 * Tz),
                                 -(R02 * Tx + R12 * Ty + R22 * Tz));
        }

        public Vec3d TransformPoint(Vec3d p) { return RotateVector(p) + Translation; }

        public Vec3d RotateVector(Vec3d v)
        {
            return new Vec3d(R00 * v.X + R01 * v.Y + R02 * v.Z, R10 * v.X + R11 * v.Y + R12 * v.Z, R20 * v.X + R21 * v.Y + R22 * v.Z);
        }

        /// <summary>Rotation = Exp(rotation vector), axis × angle in radians (Rodrigues).</summary>
        public static RigidPose FromRotationVector(Vec3d rotationVectorRad, Vec3d translationMm)
        {
            double angle = rotationVectorRad.Length;
            if (angle < 1e-300) return FromTranslation(translationMm);
            return FromQuaternion(Quatd.FromAxisAngle(rotationVectorRad * (1.0 / angle), angle), translationMm);
        }

        /// <summary>Log of the rotation: axis × angle, radians, angle in [0, π].</summary>
        public Vec3d RotationVector()
        {
            Quatd q = ToQuaternion();
            double s = Math.Sqrt(q.X * q.X + q.Y * q.Y + q.Z * q.Z);
            if (s < 1e-300) return Vec3d.Zero;
            double angle = 2.0 * Math.Atan2(s, q.W);   // w ≥ 0, so angle ≤ π
            return new Vec3d(q.X, q.Y, q.Z) * (angle / s);
        }

        public Quatd ToQuaternion() { return Quatd.FromRotationMatrix(Rotation()); }

        /// <summary>Angle of the relative rotation between two poses, radians in [0, π].</summary>
        public static double RotationAngleBetween(RigidPose a, RigidPose b)
        {
            // trace(Raᵀ Rb) = 1 + 2 cos θ; clamp for float noise.
            double tr = a.R00 * b.R00 + a.R10 * b.R10 + a.R20 * b.R20
                      + a.R01 * b.R01 + a.R11 * b.R11 + a.R21 * b.R21
                      + a.R02 * b.R02 + a.R12 * b.R12 + a.R22 * b.R22;
            double c = Math.Max(-1.0, Math.Min(1.0, 0.5 * (tr - 1.0)));
            // acos is ill-conditioned near 0: use the quaternion angle there.
            if (c > 0.999) return Quatd.AngleBetween(a.ToQuaternion(), b.ToQuaternion());
            return Math.Acos(c);
        }

        public static double TranslationDistance(RigidPose a, RigidPose b) { return (a.Translation - b.Translation).Length; }

        public double Determinant
        {
            get { return R00 * (R11 * R22 - R12 * R21) - R01 * (R10 * R22 - R12 * R20) + R02 * (R10 * R21 - R11 * R20); }
        }

        /// <summary>‖RᵀR − I‖_F, the measure the server's rigidity check uses.</summary>
        public double OrthonormalityError
        {
            get
            {
                double[] r = Rotation();
                double sum = 0;
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < 3; j++)
                    {
                        double d = r[i] * r[j] + r[3 + i] * r[3 + j] + r[6 + i] * r[6 + j] - (i == j ? 1.0 : 0.0);
                        sum += d * d;
                    }
                return Math.Sqrt(sum);
            }
        }

        public bool IsFinite
        {
            get
            {
                foreach (double v in ToWireRows()) if (!Vec3d.IsFiniteNumber(v)) return false;
                return true;
            }
        }

        /// <summary>What the server accepts: finite, ‖RᵀR − I‖_F ≤ 1e-3, det R > 0.</summary>
        public bool IsRigid { get { return IsFinite && OrthonormalityError <= 1e-3 && Determinant > 0; } }

        /// <summary>
        /// The nearest rotation (polar factor, by Newton's iteration R ← (R + R⁻ᵀ)/2, SVD-free), same
        /// translation. Poses composed in float drift off orthonormal; the server refuses them beyond
        /// 1e-3. Throws ArgumentException for a non-finite or reflecting/singular matrix, which is no
        /// rotation to repair.
        /// </summary>
        public RigidPose Orthonormalized()
        {
            if (!IsFinite) throw new ArgumentException("pose has non-finite entries");
            double[] r = Rotation();
            for (int iter = 0; iter < 30; iter++)
            {
                double det = Det3(r);
                if (!(det > 1e-9)) throw new ArgumentException("pose rotation is singular or a reflection (det " + det.ToString("R", CultureInfo.InvariantCulture) + ")");
                // R⁻ᵀ = cofactor matrix / det.
                double[] cof =
                {
                    r[4] * r[8] - r[5] * r[7], r[5] * r[6] - r[3] * r[8], r[3] * r[7] - r[4] * r[6],
                    r[2] * r[7] - r[1] * r[8], r[0] * r[8] - r[2] * r[6], r[1] * r[6] - r[0] * r[7],
                    r[1] * r[5] - r[2] * r[4], r[2] * r[3] - r[0] * r[5], r[0] * r[4] - r[1] * r[3],
                };
                double change = 0;
                for (int i = 0; i < 9; i++)
                {
                    double next = 0.5 * (r[i] + cof[i] / det);
                    change = Math.Max(change, Math.Abs(next - r[i]));
                    r[i] = next;
                }
                if (change < 1e-15) break;
            }
            return FromRotation(r, Translation);
        }

        static double Det3(double[] r)
        {
            return r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
        }

        public override string ToString()
        {
            var sb = new StringBuilder("[");
            double[] m = ToWireRows();
            for (int i = 0; i < 12; i++)
            {
                if (i > 0) sb.Append(i % 4 == 0 ? "; " : " ");
                sb.Append(m[i].ToString("G6", CultureInfo.InvariantCulture));
            }
            return sb.Append(']').ToString();
        }
    }
}
