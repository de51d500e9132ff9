// CRC-32, .ereg reading (including damaged records and a cut tail), the events file.
using System;
using System.Collections.Generic;
using System.IO;
using System.Text;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        static void FileChecks()
        {
            byte[] check = Encoding.ASCII.GetBytes("123456789");
            Check("crc32 IEEE of '123456789' = 0xCBF43926", Crc32.Compute(check, 0, check.Length) == 0xCBF43926u);
            Check("crc32 incremental = whole", Crc32.Compute(check, 4, 5, Crc32.Compute(check, 0, 4)) == 0xCBF43926u);

            string dir = Path.Combine(Path.GetTempPath(), "easyreg-cs-selftest-" + System.Diagnostics.Process.GetCurrentProcess().Id);
            Directory.CreateDirectory(dir);
            try
            {
                string path = Path.Combine(dir, "t.ereg");
                byte[] block = CameraBlock.UnitRayTable(2, 2, new float[] { 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1 });
                var rng = new Random(5);
                RigidPose rigCamera = RandomPose(rng);
                string meta = "{\"source\":\"selftest\",\"T_rig_camera\":" + MiniJson.Serialize(rigCamera.ToRowMajor16()) + "}";
                var frames = new List<RecordedFrame>();
                for (int i = 0; i < 4; i++)
                    frames.Add(new RecordedFrame
                    {
                        Sequence = (ulong)(10 + i), HostTicks = 1000000 + 222222L * i, Width = 2, Height = 2,
                        RigPose = i % 2 == 0 ? RandomPose(rng) : (RigidPose?)null, TruthCameraModel = i == 1 ? RandomPose(rng) : (RigidPose?)null,
                        Depth = new ushort[] { (ushort)i, 500, 4093, 4095 }, ActiveBrightness = new ushort[] { 1, 2, 3, (ushort)(100 + i) },
                    });
                using (var w = new RecordingWriter(path, block, meta)) foreach (RecordedFrame f in frames) w.Append(f);

                using (var r = new RecordingReader(path))
                {
                    Check("recording header: camera block kept raw", Equal(r.CameraBlock, block));
                    Check("recording metadata T_rig_camera (16 numbers)", r.RigCamera.HasValue && Same(r.RigCamera.Value, rigCamera));
                    var got = new List<RecordedFrame>(r.Frames());
                    bool same = got.Count == 4;
                    for (int i = 0; same && i < 4; i++)
                        same = got[i].Sequence == frames[i].Sequence && got[i].HostTicks == frames[i].HostTicks && Equal(got[i].Depth, frames[i].Depth) &&
                               Equal(got[i].ActiveBrightness, frames[i].ActiveBrightness) && got[i].RigPose.HasValue == frames[i].RigPose.HasValue &&
                               (!got[i].RigPose.HasValue || Same(got[i].RigPose.Value, frames[i].RigPose.Value)) &&
                               got[i].TruthCameraModel.HasValue == frames[i].TruthCameraModel.HasValue;
                    Check("recording frames read back (rig pose, ground truth, images)", same && r.CorruptRecords == 0 && !r.TruncatedTail);
                }

                // Damage: flip a byte inside record 1's images, and cut the file inside the last record.
                byte[] bytes = File.ReadAllBytes(path);
                int headerLen = 12 + (int)BitConverter.ToUInt32(bytes, 8) + 4;
                int rec0 = 8 + (int)BitConverter.ToUInt32(bytes, headerLen + 4) + 4;
                bytes[headerLen + rec0 + 8 + 30] ^= 0x55;
                File.WriteAllBytes(path, bytes);
                using (var r = new RecordingReader(path))
                {
                    var got = new List<RecordedFrame>(r.Frames());
                    Check("recording CRC mismatch: that record skipped, the rest read", got.Count == 3 && got[0].Sequence == 10 && got[1].Sequence == 12 && r.CorruptRecords == 1,
                          got.Count + " frames, " + r.CorruptRecords + " corrupt");
                }
                Array.Resize(ref bytes, bytes.Length - 7);
                File.WriteAllBytes(path, bytes);
                using (var r = new RecordingReader(path))
                {
                    var got = new List<RecordedFrame>(r.Frames());
                    Check("recording cut tail: earlier frames read, tail reported", got.Count == 2 && r.TruncatedTail);
                }
                bytes[12] ^= 1;   // inside the camera block: header CRC fails
                File.WriteAllBytes(path, bytes);
                Throws<InvalidDataException>("recording header CRC mismatch refused", () => new RecordingReader(path).Dispose());

                // 12-number T_rig_camera (older files).
                string old = Path.Combine(dir, "old.ereg");
                double[] top12 = rigCamera.ToWireRows();
                using (var w = new RecordingWriter(old, block, "{\"T_rig_camera\":" + MiniJson.Serialize(top12) + "}")) { }
                using (var r = new RecordingReader(old))
                    Check("recording metadata T_rig_camera of 12 numbers", r.RigCamera.HasValue && Same(r.RigCamera.Value, rigCamera));

                // Events file, the lines of docs/recording.md (and a last line cut short).
                string events = Path.Combine(dir, "t.ereg.events.jsonl");
                File.WriteAllText(events,
                    "{\"before_frame\": 0, \"event\": {\"type\": \"session_start\", \"camera_from_headset\": true, \"T_rig_camera\": " + MiniJson.Serialize(rigCamera.ToRowMajor16()) + "}}\n" +
                    "{\"before_frame\": 0, \"event\": {\"type\": \"roi\", \"frame\": \"world\", \"region\": {\"shape\": \"sphere\", \"center_mm\": [1, 2, 3], \"radius_mm\": 80}}}\n" +
                    "{\"before_frame\": 0, \"event\": {\"type\": \"tool_points\", \"frame\": \"camera\", \"points_mm\": [[1, 2, 3], [4, 5, 6]]}}\n" +
                    "{\"before_frame\": 2, \"event\": {\"type\": \"roi\", \"frame\": \"camera\", \"region\": {\"shape\": \"box\", \"T_frame_box\": [1,0,0,5, 0,1,0,6, 0,0,1,7, 0,0,0,1], \"half_extent_mm\": [10, 20, 30]}}}\n" +
                    "{\"before_frame\": 3, \"event\": {\"type\": \"roi\", \"frame\": \"camera\", \"region\": {\"shape\": \"everywhere\"}}}\n" +
                    "{\"before_frame\": 120, \"event\": {\"type\": \"command\", \"command\": \"register\"}}\n" +
                    "{\"before_frame\": 121, \"event\": {\"type\": \"session_end\"}}\n" +
                    "{\"before_frame\": 122, \"event\": {\"type\": \"comm");
                List<RecordedEvent> ev = EventsFile.Read(events);
                Check("events: 7 events, the cut last line ignored", ev.Count == 7, ev.Count + " events");
                if (ev.Count == 7)
                {
                    var sphere = ev[1].Message as RoiMessage;
                    var tools = ev[2].Message as ToolPoints;
                    var box = ev[3].Message as RoiMessage;
                    var clear = ev[4].Message as RoiMessage;
                    var cmd = ev[5].Message as CommandMessage;
                    Check("events session_start T_rig_camera", ev[0].Type == "session_start" && ev[0].RigCamera.HasValue && Same(ev[0].RigCamera.Value, rigCamera));
                    Check("events roi sphere in world", sphere != null && sphere.Shape == RoiShape.Sphere && sphere.Frame == RegionFrame.World && sphere.RadiusMm == 80 && sphere.CenterMm.Equals(new Vec3d(1, 2, 3)));
                    Check("events tool_points in camera", tools != null && tools.Frame == RegionFrame.Camera && Equal(tools.PointsMm, new double[] { 1, 2, 3, 4, 5, 6 }));
                    Check("events roi box before frame 2", box != null && ev[3].BeforeFrame == 2 && box.Shape == RoiShape.Box && box.BoxPose.Translation.Equals(new Vec3d(5, 6, 7)) && box.HalfExtentsMm.Equals(new Vec3d(10, 20, 30)));
                    Check("events roi everywhere = clear", clear != null && clear.Shape == RoiShape.Clear);
                    Check("events command register before frame 120", cmd != null && cmd.Command == Command.RegisterNow && ev[5].BeforeFrame == 120 && ev[6].Type == "session_end");
                }
                File.WriteAllText(events, "{\"before_frame\": 0, \"event\": {\"type\": \"roi\", \"frame\": \"world\", \"regio\": {}}}\n{\"before_frame\": 1, \"event\": {\"type\": \"session_end\"}}\n");
                Throws<InvalidDataException>("events unknown key refused, naming the line", () => EventsFile.Read(events));
            }
            finally
            {
                try { Directory.Delete(dir, true); } catch (IOException) { }
            }
        }
    }
}
