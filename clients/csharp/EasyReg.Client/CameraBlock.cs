// Camera blocks for HELLO (docs/recording.md "Camera block"): the headset's own camera model,
// sent so the server un-projects depth with this device's rays rather than a generic model.
using System;

namespace EasyReg.Client
{
    public enum CameraKind : byte { UnitRayTable = 1, Pinhole = 2, Fisheye = 3 }

    public static class CameraBlock
    {
        public const int MinSide = 2;
        public const int MaxSide = 1024;

        /// <summary>
        /// Kind 1: width·height rays, x y z float each, row-major (index v·width + u), unit length in
        /// EasyREG's camera frame (+x with u, +y with v, +z forward); (0,0,0) or z ≤ 0 = no ray.
        /// </summary>
        public static byte[] UnitRayTable(int width, int height, float[] xyz)
        {
            CheckSize(width, height);
            if (xyz == null || xyz.Length != 3L * width * height)
                throw new ArgumentException("unit-ray table needs 3·" + width + "·" + height + " floats, got " + (xyz == null ? 0 : xyz.Length));
            var w = new ByteWriter(5 + 4 * xyz.Length);
            Header(w, CameraKind.UnitRayTable, width, height);
            foreach (float v in xyz)
                if (float.IsNaN(v) || float.IsInfinity(v)) throw new ArgumentException("unit-ray table has non-finite entries");
            w.F32Array(xyz);
            return w.ToArray();
        }

        /// <summary>Kind 2: OpenCV's pinhole model with k1 k2 p1 p2 k3 distortion, pixels.</summary>
        public static byte[] Pinhole(int width, int height, double fx, double fy, double cx, double cy,
                                     double k1 = 0, double k2 = 0, double p1 = 0, double p2 = 0, double k3 = 0)
        {
            return Lens(CameraKind.Pinhole, width, height, new[] { fx, fy, cx, cy, k1, k2, p1, p2, k3 });
        }

        /// <summary>Kind 3: OpenCV's fisheye model with k1..k4, pixels.</summary>
        public static byte[] Fisheye(int width, int height, double fx, double fy, double cx, double cy,
                                     double k1 = 0, double k2 = 0, double k3 = 0, double k4 = 0)
        {
            return Lens(CameraKind.Fisheye, width, height, new[] { fx, fy, cx, cy, k1, k2, k3, k4 });
        }

        /// <summary>
        /// Byte length of the camera block starting at data[offset] (blocks carry no length of their
        /// own), after checking its kind and size fields. Throws ArgumentException saying what is wrong.
        /// </summary>
        public static int BlockLength(byte[] data, int offset, int count)
        {
            if (count < 5) throw new ArgumentException("camera block of " + count + " bytes (at least 5)");
            byte kind = data[offset];
            int width = data[offset + 1] | data[offset + 2] << 8;
            int height = data[offset + 3] | data[offset + 4] << 8;
            if (width < MinSide || height < MinSide || width > MaxSide || height > MaxSide)
                throw new ArgumentException("camera of " + width + "x" + height + " pixels (each side 2 to 1024)");
            long need;
            switch (kind)
            {
                case (byte)CameraKind.UnitRayTable: need = 5 + 12L * width * height; break;
                case (byte)CameraKind.Pinhole: need = 5 + 72; break;
                case (byte)CameraKind.Fisheye: need = 5 + 64; break;
                default: throw new ArgumentException("unknown camera kind " + kind);
            }
            if (need > count)
                throw new ArgumentException("camera block (kind " + kind + ", " + width + "x" + height + ") needs " + need + " bytes, has " + count);
            return (int)need;
        }

        /// <summary>Kind, width and height of a block, validating it is exactly one block.</summary>
        public static void Describe(byte[] block, out CameraKind kind, out int width, out int height)
        {
            if (block == null) throw new ArgumentNullException("block");
            int n = BlockLength(block, 0, block.Length);
            if (n != block.Length) throw new ArgumentException("camera block has " + (block.Length - n) + " trailing bytes");
            kind = (CameraKind)block[0];
            width = block[1] | block[2] << 8;
            height = block[3] | block[4] << 8;
        }

        static byte[] Lens(CameraKind kind, int width, int height, double[] values)
        {
            CheckSize(width, height);
            if (!(values[0] > 0) || !(values[1] > 0)) throw new ArgumentException("focal lengths must be > 0");
            var w = new ByteWriter(5 + 8 * values.Length);
            Header(w, kind, width, height);
            foreach (double v in values)
            {
                if (!Vec3d.IsFiniteNumber(v)) throw new ArgumentException("camera coefficients must be finite");
                w.F64(v);
            }
            return w.ToArray();
        }

        static void Header(ByteWriter w, CameraKind kind, int width, int height)
        {
            w.U8((byte)kind);
            w.U16((ushort)width);
            w.U16((ushort)height);
        }

        static void CheckSize(int width, int height)
        {
            if (width < MinSide || height < MinSide || width > MaxSide || height > MaxSide)
                throw new ArgumentException("camera of " + width + "x" + height + " pixels (each side 2 to 1024)");
        }
    }
}
