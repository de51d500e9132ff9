// Writes .ereg recordings (docs/recording.md) — for the self test, which must check the reader
// on files it can damage on purpose.
using System;
using System.IO;
using System.Text;

namespace EasyReg.Client.Tests
{
    public sealed class RecordingWriter : IDisposable
    {
        readonly FileStream file;

        public RecordingWriter(string path, byte[] cameraBlock, string metadataJson)
        {
            file = new FileStream(path, FileMode.Create, FileAccess.Write);
            byte[] meta = Encoding.UTF8.GetBytes(metadataJson);
            var b = new MemoryStream();
            b.Write(Encoding.ASCII.GetBytes("EREG"), 0, 4);
            U16(b, 1);
            U16(b, 0);
            U32(b, (uint)(cameraBlock.Length + 4 + meta.Length));
            b.Write(cameraBlock, 0, cameraBlock.Length);
            U32(b, (uint)meta.Length);
            b.Write(meta, 0, meta.Length);
            byte[] header = b.ToArray();
            U32(b, Crc32.Compute(header, 0, header.Length));
            byte[] all = b.ToArray();
            file.Write(all, 0, all.Length);
        }

        public void Append(RecordedFrame f)
        {
            var b = new MemoryStream();
            b.Write(Encoding.ASCII.GetBytes("FRAM"), 0, 4);
            U32(b, 0);   // patched
            U64(b, f.Sequence);
            U64(b, (ulong)f.HostTicks);
            b.WriteByte((byte)((f.RigPose.HasValue ? 1 : 0) | (f.TruthCameraModel.HasValue ? 2 : 0) | (f.ServerDropped ? 4 : 0)));
            b.Write(new byte[3], 0, 3);
            U16(b, (ushort)f.Width);
            U16(b, (ushort)f.Height);
            if (f.RigPose.HasValue) Pose(b, f.RigPose.Value);
            if (f.TruthCameraModel.HasValue) Pose(b, f.TruthCameraModel.Value);
            foreach (ushort v in f.Depth) U16(b, v);
            foreach (ushort v in f.ActiveBrightness) U16(b, v);
            byte[] rec = b.ToArray();
            uint payload = (uint)(rec.Length - 8);
            rec[4] = (byte)payload; rec[5] = (byte)(payload >> 8); rec[6] = (byte)(payload >> 16); rec[7] = (byte)(payload >> 24);
            uint crc = Crc32.Compute(rec, 4, rec.Length - 4);
            file.Write(rec, 0, rec.Length);
            var c = new MemoryStream();
            U32(c, crc);
            file.Write(c.ToArray(), 0, 4);
        }

        public void Dispose() { file.Dispose(); }

        static void Pose(Stream s, RigidPose T) { foreach (double v in T.ToWireRows()) U64(s, (ulong)BitConverter.DoubleToInt64Bits(v)); }
        static void U16(Stream s, ushort v) { s.WriteByte((byte)v); s.WriteByte((byte)(v >> 8)); }
        static void U32(Stream s, uint v) { U16(s, (ushort)v); U16(s, (ushort)(v >> 16)); }
        static void U64(Stream s, ulong v) { U32(s, (uint)v); U32(s, (uint)(v >> 32)); }
    }
}
