// The JSON lines the network modes write (one object per line, keys in a fixed order), and a
// file writer that flushes each line so a test reading it mid-run sees whole lines.
using System;
using System.Collections.Generic;
using System.IO;
using System.Text;

namespace EasyReg.Client.Tests
{
    /// <summary>A JSON object with keys in insertion order.</summary>
    public sealed class JsonLine
    {
        readonly StringBuilder sb = new StringBuilder("{");
        bool first = true;

        public JsonLine Add(string key, object value)
        {
            if (!first) sb.Append(',');
            first = false;
            MiniJson.WriteString(sb, key);
            sb.Append(':').Append(MiniJson.Serialize(value));
            return this;
        }

        public override string ToString() { return sb.ToString() + "}"; }
    }

    public sealed class JsonLinesWriter : IDisposable
    {
        readonly StreamWriter writer;
        readonly object gate = new object();

        public JsonLinesWriter(string path)
        {
            writer = new StreamWriter(path, false, new UTF8Encoding(false));
        }

        public void Write(string line)
        {
            lock (gate)
            {
                writer.Write(line);
                writer.Write('\n');
                writer.Flush();
            }
        }

        public void Dispose() { lock (gate) writer.Dispose(); }
    }

    public static class Lines
    {
        public static string Pose(PoseMessage m, long receivedHostTicks)
        {
            return new JsonLine()
                .Add("frame_sequence", m.FrameSequence)
                .Add("host_ticks", m.HostTicks)
                .Add("state", (int)m.State)
                .Add("reason", (int)m.Reason)
                .Add("flags", (int)m.Flags)
                .Add("T_camera_model", m.CameraModel.ToWireRows())
                .Add("T_world_model", m.WorldModel.ToWireRows())
                .Add("rmse_mm", (double)m.RmseMm)
                .Add("inlier_fraction", (double)m.InlierFraction)
                .Add("latency_ms", (double)m.LatencyMs)
                .Add("scene_points", m.ScenePoints)
                .Add("linear_velocity_mm_s", m.LinearVelocityMmS.ToArray())
                .Add("angular_velocity_deg_s", m.AngularVelocityDegS.ToArray())
                .Add("received_host_ticks", receivedHostTicks)
                .ToString();
        }

        /// <summary>{"status": the server's object}: embedded as sent unless it is not one line of valid JSON.</summary>
        public static string Status(StatusMessage m)
        {
            object value;
            if (m.ParseError == null && m.Json.IndexOf('\n') < 0 && m.Json.IndexOf('\r') < 0) value = new RawJson(m.Json.Trim());
            else if (m.ParseError == null) value = m.Fields;
            else value = new Dictionary<string, object> { { "unparsed", m.Json }, { "parse_error", m.ParseError } };
            return new JsonLine().Add("status", value).ToString();
        }

        public static string Display(long tHostTicks, DisplayPose d)
        {
            return new JsonLine()
                .Add("t_host_ticks", tHostTicks)
                .Add("has_pose", d.HasPose)
                .Add("stale", d.Stale)
                .Add("world", d.IsWorld)
                .Add("age_s", d.HasPose ? (object)d.AgeS : null)
                .Add("extrapolated", d.Extrapolated)
                .Add("state", (int)d.State)
                .Add("frame_sequence", d.HasPose ? (object)d.FrameSequence : null)
                .Add("pose", d.HasPose ? d.Pose.ToWireRows() : null)
                .ToString();
        }
    }
}
