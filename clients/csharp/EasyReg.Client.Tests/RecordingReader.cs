// Reads .ereg recordings (docs/recording.md): the header (camera block kept raw, to send in
// HELLO as is; metadata JSON) and the CRC-checked frame records, skipping damaged ones the way
// the C++ reader does (scan to the next FRAM whose record checks out).
using System;
using System.Collections.Generic;
using System.IO;
using System.Text;

namespace EasyReg.Client.Tests
{
    public sealed class RecordedFrame
    {
        public ulong Sequence;
        public long HostTicks;
        public RigidPose? RigPose;          // T_world_rig, mm
        public RigidPose? TruthCameraModel;  // ground-truth T_camera_model, mm
        public bool ServerDropped;          // flag bit 2: serve received it but a newer frame won
        public int Width, Height;
        public ushort[] Depth, ActiveBrightness;
    }

    public sealed class RecordingReader : IDisposable
    {
        const uint MaxHeader = 64u * 1024 * 1024;
        const uint MaxRecordPayload = 8u * 1024 * 1024 + 4096;
        static readonly byte[] FileMagic = Encoding.ASCII.GetBytes("EREG");
        static readonly byte[] RecordMagic = Encoding.ASCII.GetBytes("FRAM");

        readonly FileStream file;
        readonly string path;
        long offset;

        public byte[] CameraBlock { get; private set; }
        public string MetadataJson { get; private set; }
        public Dictionary<string, object> Metadata { get; private set; }
        /// <summary>From metadata T_rig_camera (16 numbers, or 12 in older files), or null.</summary>
        public RigidPose? RigCamera { get; private set; }
        public int CorruptRecords { get; private set; }
        public bool TruncatedTail { get; private set; }

        public RecordingReader(string path)
        {
            this.path = path;
            file = new FileStream(path, FileMode.Open, FileAccess.Read, FileShare.Read, 1 << 20);
            try { ReadHeader(); }
            catch { file.Dispose(); throw; }
        }

        public void Dispose() { file.Dispose(); }

        void ReadHeader()
        {
            var fixedPart = new byte[12];
            if (!ReadAt(0, fixedPart, 12)) throw new InvalidDataException(path + ": too short to be a recording");
            for (int i = 0; i < 4; i++)
                if (fixedPart[i] != FileMagic[i]) throw new InvalidDataException(path + ": not an .ereg recording (bad magic)");
            int version = fixedPart[4] | fixedPart[5] << 8;
            if (version != 1) throw new InvalidDataException(path + ": recording version " + version + " is not supported (this reads 1)");
            uint headerLen = U32(fixedPart, 8);
            if (headerLen > MaxHeader || 12L + headerLen + 4 > file.Length)
                throw new InvalidDataException(path + ": header is truncated or damaged (declares " + headerLen + " bytes)");
            var header = new byte[12 + headerLen + 4];
            if (!ReadAt(0, header, header.Length)) throw new InvalidDataException(path + ": cannot read header");
            if (U32(header, 12 + (int)headerLen) != Crc32.Compute(header, 0, 12 + (int)headerLen))
                throw new InvalidDataException(path + ": header CRC mismatch: the header (camera model) is damaged");
            int camLen;
            try { camLen = EasyReg.Client.CameraBlock.BlockLength(header, 12, (int)headerLen); }
            catch (ArgumentException e) { throw new InvalidDataException(path + " (camera block): " + e.Message); }
            CameraBlock = new byte[camLen];
            Buffer.BlockCopy(header, 12, CameraBlock, 0, camLen);
            int metaAt = 12 + camLen;
            if (headerLen - camLen < 4) throw new InvalidDataException(path + ": header has no metadata length");
            uint metaLen = U32(header, metaAt);
            if (metaLen > headerLen - camLen - 4) throw new InvalidDataException(path + ": metadata length " + metaLen + " exceeds the header");
            MetadataJson = Encoding.UTF8.GetString(header, metaAt + 4, (int)metaLen);
            Metadata = MetadataJson.Trim().Length == 0 ? new Dictionary<string, object>() : MiniJson.ParseObject(MetadataJson);
            object rc;
            if (Metadata.TryGetValue("T_rig_camera", out rc) && rc != null)
                RigCamera = PoseFromJson(rc, "metadata T_rig_camera");
            offset = header.Length;
        }

        /// <summary>16 (or 12) numbers row-major, or {translation_mm, rotation_deg}, as the C++ JSON codec reads poses.</summary>
        public static RigidPose PoseFromJson(object value, string what)
        {
            var obj = value as Dictionary<string, object>;
            if (obj != null)
            {
                Vec3d t = Vec3d.Zero, r = Vec3d.Zero;
                object v;
                if (obj.TryGetValue("translation_mm", out v)) t = Vec3FromJson(v, what + ".translation_mm");
                if (obj.TryGetValue("rotation_deg", out v)) r = Vec3FromJson(v, what + ".rotation_deg");
                foreach (string k in obj.Keys)
                    if (k != "translation_mm" && k != "rotation_deg") throw new FormatException(what + ": unknown key '" + k + "'");
                return RigidPose.FromRotationVector(r * (Math.PI / 180.0), t);
            }
            var list = value as List<object>;
            if (list == null || (list.Count != 16 && list.Count != 12)) throw new FormatException(what + " must be 16 numbers (a 4x4 matrix, row-major)");
            var m = new double[list.Count];
            for (int i = 0; i < list.Count; i++)
            {
                if (!(list[i] is double)) throw new FormatException(what + ": element " + i + " is not a number");
                m[i] = (double)list[i];
            }
            RigidPose T;
            try { T = RigidPose.FromRowMajor(m); }
            catch (ArgumentException e) { throw new FormatException(what + ": " + e.Message); }
            if (!T.IsRigid) throw new FormatException(what + " is not a rigid transform");
            return T;
        }

        public static Vec3d Vec3FromJson(object value, string what)
        {
            var list = value as List<object>;
            if (list == null || list.Count != 3 || !(list[0] is double) || !(list[1] is double) || !(list[2] is double))
                throw new FormatException(what + " must be 3 numbers");
            var v = new Vec3d((double)list[0], (double)list[1], (double)list[2]);
            if (!v.IsFinite) throw new FormatException(what + " is not finite");
            return v;
        }

        /// <summary>The next intact frame, or null at the end.</summary>
        public RecordedFrame Next()
        {
            long size = file.Length;
            var head = new byte[8];
            while (offset < size)
            {
                long left = size - offset;
                if (left < 8 || !ReadAt(offset, head, 8)) { TruncatedTail = true; offset = size; return null; }
                bool magicOk = head[0] == RecordMagic[0] && head[1] == RecordMagic[1] && head[2] == RecordMagic[2] && head[3] == RecordMagic[3];
                uint payload = U32(head, 4);
                if (magicOk && payload <= MaxRecordPayload && 8L + payload + 4 > left && FindMagic(offset + 4) < 0)
                {
                    TruncatedTail = true;   // the partial last record of a crash
                    offset = size;
                    return null;
                }
                if (magicOk && payload <= MaxRecordPayload && 8L + payload + 4 <= left)
                {
                    var rec = new byte[8 + payload + 4];
                    if (ReadAt(offset, rec, rec.Length) && U32(rec, 8 + (int)payload) == Crc32.Compute(rec, 4, 4 + (int)payload))
                    {
                        RecordedFrame f = ParseRecord(rec, 8, (int)payload);
                        if (f != null)
                        {
                            offset += rec.Length;
                            return f;
                        }
                    }
                }
                CorruptRecords++;
                long later = FindMagic(offset + 1);
                offset = later >= 0 ? later : size;
            }
            return null;
        }

        public IEnumerable<RecordedFrame> Frames()
        {
            RecordedFrame f;
            while ((f = Next()) != null) yield return f;
        }

        static RecordedFrame ParseRecord(byte[] b, int at, int n)
        {
            int end = at + n;
            if (n < 24) return null;
            var f = new RecordedFrame();
            f.Sequence = U64(b, at);
            f.HostTicks = (long)U64(b, at + 8);
            byte flags = b[at + 16];
            f.Width = b[at + 20] | b[at + 21] << 8;
            f.Height = b[at + 22] | b[at + 23] << 8;
            int p = at + 24;
            if ((flags & 1) != 0) { if (p + 96 > end) return null; f.RigPose = PoseAt(b, p); p += 96; }
            if ((flags & 2) != 0) { if (p + 96 > end) return null; f.TruthCameraModel = PoseAt(b, p); p += 96; }
            f.ServerDropped = (flags & 4) != 0;
            long pixels = (long)f.Width * f.Height;
            if (p + 4 * pixels != end) return null;   // CRC-valid but inconsistent: treated as damage
            f.Depth = new ushort[pixels];
            f.ActiveBrightness = new ushort[pixels];
            for (int i = 0; i < pixels; i++) f.Depth[i] = (ushort)(b[p + 2 * i] | b[p + 2 * i + 1] << 8);
            p += 2 * (int)pixels;
            for (int i = 0; i < pixels; i++) f.ActiveBrightness[i] = (ushort)(b[p + 2 * i] | b[p + 2 * i + 1] << 8);
            return f;
        }

        static RigidPose PoseAt(byte[] b, int at)
        {
            var m = new double[12];
            for (int i = 0; i < 12; i++) m[i] = BitConverter.Int64BitsToDouble((long)U64(b, at + 8 * i));
            return RigidPose.FromWireRows(m);
        }

        long FindMagic(long from)
        {
            var buf = new byte[1 << 20];
            long size = file.Length;
            while (from + 4 <= size)
            {
                int n = (int)Math.Min(buf.Length, size - from);
                if (!ReadAt(from, buf, n)) return -1;
                for (int i = 0; i + 4 <= n; i++)
                    if (buf[i] == 'F' && buf[i + 1] == 'R' && buf[i + 2] == 'A' && buf[i + 3] == 'M') return from + i;
                if (n < 4) break;
                from += n - 3;   // overlap so a magic split across chunks is found
            }
            return -1;
        }

        bool ReadAt(long at, byte[] buf, int n)
        {
            if (at + n > file.Length) return false;
            file.Seek(at, SeekOrigin.Begin);
            int got = 0;
            while (got < n)
            {
                int r = file.Read(buf, got, n - got);
                if (r <= 0) return false;
                got += r;
            }
            return true;
        }

        static uint U32(byte[] b, int at) { return (uint)(b[at] | b[at + 1] << 8 | b[at + 2] << 16 | b[at + 3] << 24); }
        static ulong U64(byte[] b, int at) { return U32(b, at) | (ulong)U32(b, at + 4) << 32; }
    }
}
