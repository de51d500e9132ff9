// A unit quaternion (x, y, z, w) in double precision, Hamilton convention: the rotation matrix
// is the standard formula, so q1 * q2 rotates by q2 first, like the matrices.
using System;
using System.Globalization;

namespace EasyReg.Client
{
    public struct Quatd
    {
        public double X, Y, Z, W;

        public Quatd(double x, double y, double z, double w) { X = x; Y = y; Z = z; W = w; }

        public static readonly Quatd Identity = new Quatd(0, 0, 0, 1);

        public double Norm { get { return Math.Sqrt(X * X + Y * Y + Z * Z + W * W); } }

        public Quatd Normalized()
        {
            double n = Norm;
            if (!(n > 0) || !Vec3d.IsFiniteNumber(n)) throw new ArgumentException("quaternion of zero or non-finite norm");
            return new Quatd(X / n, Y / n, Z / n, W / n);
        }

        public Quatd Conjugate() { return new Quatd(-X, -Y, -Z, W); }

        public static Quatd operator *(Quatd a, Quatd b)
        {
            return new Quatd(
                a.W * b.X + a.X * b.W + a.Y * b.Z - a.Z * b.Y,
                a.W * b.Y - a.X * b.Z + a.Y * b.W + a.Z * b.X,
                a.W * b.Z + a.X * b.Y - a.Y * b.X + a.Z * b.W,
                a.W * b.W - a.X * b.X - a.Y * b.Y - a.Z * b.Z);
        }

        public static Quatd FromAxisAngle(Vec3d axis, double angleRad)
        {
            Vec3d a = axis.Normalized();
            double s = Math.Sin(0.5 * angleRad);
            return new Quatd(a.X * s, a.Y * s, a.Z * s, Math.Cos(0.5 * angleRad));
        }

        /// <summary>
        /// Quaternion of a rotation matrix (row-major m[r*3+c]), by Shepperd's method: the largest
        /// of w, x, y, z is computed first, so no branch divides by a small number. The sign is
        /// chosen so that w ≥ 0. A slightly non-orthonormal input gives the quaternion of a nearby
        /// rotation (normalised), which is what makes it usable for orthonormalisation.
        /// </summary>
        public static Quatd FromRotationMatrix(double[] m)
        {
            double m00 = m[0], m01 = m[1], m02 = m[2], m10 = m[3], m11 = m[4], m12 = m[5], m20 = m[6], m21 = m[7], m22 = m[8];
            double trace = m00 + m11 + m22;
            Quatd q;
            if (trace > m00 && trace > m11 && trace > m22)
            {
                double s = 2.0 * Math.Sqrt(1.0 + trace);
                q = new Quatd((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s);
            }
            else if (m00 > m11 && m00 > m22)
            {
                double s = 2.0 * Math.Sqrt(Math.Max(1e-300, 1.0 + m00 - m11 - m22));
                q = new Quatd(0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s);
            }
            else if (m11 > m22)
            {
                double s = 2.0 * Math.Sqrt(Math.Max(1e-300, 1.0 + m11 - m00 - m22));
                q = new Quatd((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s);
            }
            else
            {
                double s = 2.0 * Math.Sqrt(Math.Max(1e-300, 1.0 + m22 - m00 - m11));
                q = new Quatd((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s);
            }
            if (q.W < 0) q = new Quatd(-q.X, -q.Y, -q.Z, -q.W);
            return q.Normalized();
        }

        /// <summary>The standard (Hamilton) rotation matrix, row-major 3x3.</summary>
        public double[] ToRotationMatrix()
        {
            double x = X, y = Y, z = Z, w = W;
            return new[]
            {
                1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
            };
        }

        public Vec3d Rotate(Vec3d v)
        {
            double[] m = ToRotationMatrix();
            return new Vec3d(m[0] * v.X + m[1] * v.Y + m[2] * v.Z,
                             m[3] * v.X + m[4] * v.Y + m[5] * v.Z,
                             m[6] * v.X + m[7] * v.Y + m[8] * v.Z);
        }

        /// <summary>Angle of the rotation from a to b, radians in [0, π] (q and −q are the same).</summary>
        public static double AngleBetween(Quatd a, Quatd b)
        {
            double d = Math.Abs(a.X * b.X + a.Y * b.Y + a.Z * b.Z + a.W * b.W) / (a.Norm * b.Norm);
            return 2.0 * Math.Acos(Math.Min(1.0, d));
        }

        public override string ToString()
        {
            return string.Format(CultureInfo.InvariantCulture, "(x {0:R}, y {1:R}, z {2:R}, w {3:R})", X, Y, Z, W);
        }
    }
}
