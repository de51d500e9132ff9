// Little-endian byte writing and reading, explicit per byte so the code is right on any
// platform (BitConverter follows the host's byte order).
using System;
using System.Text;

namespace EasyReg.Client
{
    /// <summary>Appends little-endian values to a growable buffer that can be reused across messages.</summary>
    internal sealed class ByteWriter
    {
        public byte[] Buffer;
        public int Length;

        public ByteWriter(int capacity = 256) { Buffer = new byte[Math.Max(16, capacity)]; }

        public void Reset() { Length = 0; }

        public void Ensure(int more)
        {
            long need = (long)Length + more;
            if (need <= Buffer.Length) return;
            long size = Math.Max(need, 2L * Buffer.Length);
            if (size > int.MaxValue) size = need;
            Array.Resize(ref Buffer, (int)size);
        }

        public void U8(byte v) { Ensure(1); Buffer[Length++] = v; }

        public void U16(ushort v) { Ensure(2); Buffer[Length++] = (byte)v; Buffer[Length++] = (byte)(v >> 8); }

        public void U32(uint v)
        {
            Ensure(4);
            Buffer[Length++] = (byte)v; Buffer[Length++] = (byte)(v >> 8);
            Buffer[Length++] = (byte)(v >> 16); Buffer[Length++] = (byte)(v >> 24);
        }

        public void U64(ulong v) { U32((uint)v); U32((uint)(v >> 32)); }
        public void I64(long v) { U64((ulong)v); }
        public void F64(double v) { I64(BitConverter.DoubleToInt64Bits(v)); }
        public void F32(float v) { U32(SingleBits(v)); }

        public void Bytes(byte[] b, int offset, int count)
        {
            Ensure(count);
            System.Buffer.BlockCopy(b, offset, Buffer, Length, count);
            Length += count;
        }

        /// <summary>Floats in bulk (the unit-ray table is 786,432 of them).</summary>
        public void F32Array(float[] a)
        {
            Ensure(4 * a.Length);
            if (BitConverter.IsLittleEndian)
            {
                System.Buffer.BlockCopy(a, 0, Buffer, Length, 4 * a.Length);
                Length += 4 * a.Length;
            }
            else
            {
                foreach (float v in a) F32(v);
            }
        }

        public void Zeros(int n) { Ensure(n); Array.Clear(Buffer, Length, n); Length += n; }

        public void U16Array(ushort[] a, int count)
        {
            Ensure(2 * count);
            if (BitConverter.IsLittleEndian)
            {
                System.Buffer.BlockCopy(a, 0, Buffer, Length, 2 * count);
                Length += 2 * count;
            }
            else
            {
                for (int i = 0; i < count; i++) { Buffer[Length++] = (byte)a[i]; Buffer[Length++] = (byte)(a[i] >> 8); }
            }
        }

        public void PatchU32(int at, uint v)
        {
            Buffer[at] = (byte)v; Buffer[at + 1] = (byte)(v >> 8); Buffer[at + 2] = (byte)(v >> 16); Buffer[at + 3] = (byte)(v >> 24);
        }

        /// <summary>
        /// u16 length then UTF-8, cut to at most 1024 bytes on a character boundary. The C++ server
        /// cuts its strings at exactly 1024 bytes, possibly inside a character (a reader then sees
        /// U+FFFD); cutting whole characters is stricter and never sends invalid UTF-8.
        /// </summary>
        public void String(string s)
        {
            byte[] b = Encoding.UTF8.GetBytes(s ?? "");
            int n = b.Length;
            if (n > Protocol.MaxText)
            {
                n = Protocol.MaxText;
                while (n > 0 && (b[n] & 0xC0) == 0x80) n--;   // don't split a multi-byte character
            }
            U16((ushort)n);
            Bytes(b, 0, n);
        }

        public void Pose(RigidPose T)
        {
            F64(T.R00); F64(T.R01); F64(T.R02); F64(T.Tx);
            F64(T.R10); F64(T.R11); F64(T.R12); F64(T.Ty);
            F64(T.R20); F64(T.R21); F64(T.R22); F64(T.Tz);
        }

        public void Vec3(Vec3d v) { F64(v.X); F64(v.Y); F64(v.Z); }
        public void Vec3f(Vec3d v) { F32((float)v.X); F32((float)v.Y); F32((float)v.Z); }

        public byte[] ToArray()
        {
            var b = new byte[Length];
            System.Buffer.BlockCopy(Buffer, 0, b, 0, Length);
            return b;
        }

        static uint SingleBits(float v)
        {
            // BitConverter.SingleToInt32Bits is not in .NET Standard 2.0.
            byte[] b = BitConverter.GetBytes(v);
            if (!BitConverter.IsLittleEndian) Array.Reverse(b);
            return (uint)(b[0] | b[1] << 8 | b[2] << 16 | b[3] << 24);
        }
    }

    /// <summary>Reads little-endian values; running past the end is malformed, naming the field.</summary>
    internal sealed class ByteReader
    {
        readonly byte[] data;
        readonly int end;
        readonly string context;
        public int Position;

        public ByteReader(byte[] data, int offset, int count, string context)
        {
            this.data = data;
            Position = offset;
            end = offset + count;
            this.context = context;
        }

        public int Remaining { get { return end - Position; } }

        void Need(int n, string what)
        {
            if (Remaining < n)
                throw new ProtocolException(ErrorCode.Malformed, context + ": truncated at " + what);
        }

        public byte U8(string what) { Need(1, what); return data[Position++]; }

        public ushort U16(string what)
        {
            Need(2, what);
            ushort v = (ushort)(data[Position] | data[Position + 1] << 8);
            Position += 2;
            return v;
        }

        public uint U32(string what)
        {
            Need(4, what);
            uint v = (uint)(data[Position] | data[Position + 1] << 8 | data[Position + 2] << 16 | data[Position + 3] << 24);
            Position += 4;
            return v;
        }

        public ulong U64(string what) { Need(8, what); ulong lo = U32(what); ulong hi = U32(what); return lo | hi << 32; }
        public long I64(string what) { return (long)U64(what); }
        public double F64(string what) { return BitConverter.Int64BitsToDouble(I64(what)); }

        public float F32(string what)
        {
            Need(4, what);
            float v;
            if (BitConverter.IsLittleEndian) v = BitConverter.ToSingle(data, Position);
            else
            {
                var b = new byte[4];
                System.Buffer.BlockCopy(data, Position, b, 0, 4);
                Array.Reverse(b);
                v = BitConverter.ToSingle(b, 0);
            }
            Position += 4;
            return v;
        }

        public byte[] Bytes(int n, string what)
        {
            Need(n, what);
            var b = new byte[n];
            System.Buffer.BlockCopy(data, Position, b, 0, n);
            Position += n;
            return b;
        }

        public void Skip(int n, string what) { Need(n, what); Position += n; }

        public ushort[] U16Array(int count, string what)
        {
            Need(2 * count, what);
            var a = new ushort[count];
            if (BitConverter.IsLittleEndian) System.Buffer.BlockCopy(data, Position, a, 0, 2 * count);
            else for (int i = 0; i < count; i++) a[i] = (ushort)(data[Position + 2 * i] | data[Position + 2 * i + 1] << 8);
            Position += 2 * count;
            return a;
        }

        /// <summary>u16 length (≤ 1024, else malformed) then UTF-8 (invalid sequences become U+FFFD).</summary>
        public string String(string what)
        {
            ushort n = U16(what);
            if (n > Protocol.MaxText) throw new ProtocolException(ErrorCode.Malformed, what + " is " + n + " bytes (at most 1024)");
            Need(n, what);
            string s = Encoding.UTF8.GetString(data, Position, n);
            Position += n;
            return s;
        }

        /// <summary>A pose from the wire must be finite and rigid, as the server checks.</summary>
        public RigidPose Pose(string what)
        {
            Need(96, what);
            var m = new double[12];
            for (int i = 0; i < 12; i++) m[i] = F64(what);
            RigidPose T = RigidPose.FromWireRows(m);
            if (!T.IsFinite) throw new ProtocolException(ErrorCode.Malformed, what + " has non-finite entries");
            if (T.OrthonormalityError > 1e-3 || T.Determinant < 0)
                throw new ProtocolException(ErrorCode.Malformed, what + " is not a rigid transform (its rotation part is not orthonormal)");
            return T;
        }

        public Vec3d Vec3(string what)
        {
            var v = new Vec3d(F64(what), F64(what), F64(what));
            if (!v.IsFinite) throw new ProtocolException(ErrorCode.Malformed, what + " is not finite");
            return v;
        }

        public Vec3d Vec3f(string what) { return new Vec3d(F32(what), F32(what), F32(what)); }
    }
}
