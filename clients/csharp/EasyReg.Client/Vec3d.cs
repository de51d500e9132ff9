// A 3-vector in double precision; the unit is the caller's (mm, m, deg/s...).
using System;
using System.Globalization;

namespace EasyReg.Client
{
    public struct Vec3d : IEquatable<Vec3d>
    {
        public double X, Y, Z;

        public Vec3d(double x, double y, double z) { X = x; Y = y; Z = z; }

        public static readonly Vec3d Zero = new Vec3d(0, 0, 0);

        public double this[int i]
        {
            get
            {
                switch (i) { case 0: return X; case 1: return Y; case 2: return Z; }
                throw new ArgumentOutOfRangeException("i");
            }
            set
            {
                switch (i) { case 0: X = value; return; case 1: Y = value; return; case 2: Z = value; return; }
                throw new ArgumentOutOfRangeException("i");
            }
        }

        public double Length { get { return Math.Sqrt(X * X + Y * Y + Z * Z); } }
        public bool IsFinite { get { return IsFiniteNumber(X) && IsFiniteNumber(Y) && IsFiniteNumber(Z); } }

        public Vec3d Normalized()
        {
            double n = Length;
            return n > 0 ? this * (1.0 / n) : Zero;
        }

        public static double Dot(Vec3d a, Vec3d b) { return a.X * b.X + a.Y * b.Y + a.Z * b.Z; }

        public static Vec3d Cross(Vec3d a, Vec3d b)
        {
            return new Vec3d(a.Y * b.Z - a.Z * b.Y, a.Z * b.X - a.X * b.Z, a.X * b.Y - a.Y * b.X);
        }

        /// <summary>Component-wise product, e.g. an axis flip given as a vector of signs.</summary>
        public static Vec3d Scale(Vec3d a, Vec3d b) { return new Vec3d(a.X * b.X, a.Y * b.Y, a.Z * b.Z); }

        public static Vec3d operator +(Vec3d a, Vec3d b) { return new Vec3d(a.X + b.X, a.Y + b.Y, a.Z + b.Z); }
        public static Vec3d operator -(Vec3d a, Vec3d b) { return new Vec3d(a.X - b.X, a.Y - b.Y, a.Z - b.Z); }
        public static Vec3d operator -(Vec3d a) { return new Vec3d(-a.X, -a.Y, -a.Z); }
        public static Vec3d operator *(Vec3d a, double s) { return new Vec3d(a.X * s, a.Y * s, a.Z * s); }
        public static Vec3d operator *(double s, Vec3d a) { return new Vec3d(a.X * s, a.Y * s, a.Z * s); }

        public double[] ToArray() { return new[] { X, Y, Z }; }

        public static Vec3d FromArray(double[] v, int offset = 0)
        {
            if (v == null || v.Length < offset + 3) throw new ArgumentException("need 3 numbers");
            return new Vec3d(v[offset], v[offset + 1], v[offset + 2]);
        }

        public bool Equals(Vec3d o) { return X == o.X && Y == o.Y && Z == o.Z; }
        public override bool Equals(object obj) { return obj is Vec3d && Equals((Vec3d)obj); }
        public override int GetHashCode() { return X.GetHashCode() ^ (Y.GetHashCode() * 397) ^ (Z.GetHashCode() * 7919); }

        public override string ToString()
        {
            return string.Format(CultureInfo.InvariantCulture, "({0:R}, {1:R}, {2:R})", X, Y, Z);
        }

        // double.IsFinite is not in .NET Standard 2.0.
        internal static bool IsFiniteNumber(double v) { return !double.IsNaN(v) && !double.IsInfinity(v); }
    }
}
