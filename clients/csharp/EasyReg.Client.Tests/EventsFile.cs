// The events file beside a recording (docs/recording.md "Events file"): one JSON object per
// line, {"before_frame": N, "event": {...}}, each event applied before the record with index N.
// Strict like the C++ reader: an unknown key or type names its line; a last line cut short by
// a crash is ignored.
using System;
using System.Collections.Generic;
using System.IO;

namespace EasyReg.Client.Tests
{
    public sealed class RecordedEvent
    {
        public long BeforeFrame;
        /// <summary>session_start, roi, tool_points, command, session_end.</summary>
        public string Type;
        /// <summary>RoiMessage, ToolPoints or CommandMessage for those types; null otherwise.</summary>
        public Message Message;
        /// <summary>session_start's T_rig_camera, when it has one.</summary>
        public RigidPose? RigCamera;
    }

    public static class EventsFile
    {
        public static List<RecordedEvent> Read(string path)
        {
            var events = new List<RecordedEvent>();
            string[] lines = File.ReadAllLines(path);
            for (int i = 0; i < lines.Length; i++)
            {
                if (lines[i].Trim().Length == 0) continue;
                try
                {
                    events.Add(ParseLine(lines[i]));
                }
                catch (FormatException e)
                {
                    bool last = true;
                    for (int j = i + 1; j < lines.Length; j++) if (lines[j].Trim().Length > 0) last = false;
                    if (last) break;   // a last line cut short by a crash, as the C++ reader ignores it
                    throw new InvalidDataException(path + " line " + (i + 1) + ": " + e.Message);
                }
            }
            return events;
        }

        public static RecordedEvent ParseLine(string line)
        {
            Dictionary<string, object> o = MiniJson.ParseObject(line);
            Keys(o, "", "before_frame", "event");
            var e = new RecordedEvent();
            double before = Number(o, "before_frame");
            if (before < 0 || before != Math.Floor(before)) throw new FormatException("before_frame must be a whole number ≥ 0");
            e.BeforeFrame = (long)before;
            var ev = Object(o, "event");
            e.Type = Text(ev, "type", "event.");
            switch (e.Type)
            {
                case "session_start":
                    Keys(ev, "event.", "type", "camera_from_headset", "T_rig_camera");
                    if (ev.ContainsKey("T_rig_camera")) e.RigCamera = RecordingReader.PoseFromJson(ev["T_rig_camera"], "event.T_rig_camera");
                    break;
                case "session_end":
                    Keys(ev, "event.", "type");
                    break;
                case "roi":
                    Keys(ev, "event.", "type", "frame", "region");
                    e.Message = Region(Object(ev, "region"), Frame(Text(ev, "frame", "event.")));
                    break;
                case "tool_points":
                {
                    Keys(ev, "event.", "type", "frame", "points_mm");
                    var pts = ev["points_mm"] as List<object>;
                    if (pts == null) throw new FormatException("event.points_mm must be an array");
                    var xyz = new double[3 * pts.Count];
                    for (int i = 0; i < pts.Count; i++)
                    {
                        Vec3d p = RecordingReader.Vec3FromJson(pts[i], "event.points_mm[]");
                        xyz[3 * i] = p.X; xyz[3 * i + 1] = p.Y; xyz[3 * i + 2] = p.Z;
                    }
                    e.Message = new ToolPoints { Frame = Frame(Text(ev, "frame", "event.")), PointsMm = xyz };
                    break;
                }
                case "command":
                {
                    Keys(ev, "event.", "type", "command");
                    Command c;
                    string name = Text(ev, "command", "event.");
                    if (!Commands.TryParse(name, out c)) throw new FormatException("unknown command '" + name + "'");
                    e.Message = new CommandMessage { Command = c };
                    break;
                }
                default:
                    throw new FormatException("unknown event type '" + e.Type + "'");
            }
            return e;
        }

        static RoiMessage Region(Dictionary<string, object> r, RegionFrame frame)
        {
            string shape = r.ContainsKey("shape") ? Text(r, "shape", "event.region.") : Text(r, "type", "event.region.");
            switch (shape)
            {
                case "sphere":
                {
                    Keys(r, "event.region.", "shape", "type", "center_mm", "radius_mm");
                    double radius = Number(r, "radius_mm");
                    if (!(radius > 0) || double.IsInfinity(radius)) throw new FormatException("event.region.radius_mm must be > 0");
                    return RoiMessage.Sphere(frame, RecordingReader.Vec3FromJson(Required(r, "center_mm"), "event.region.center_mm"), radius);
                }
                case "box":
                {
                    Keys(r, "event.region.", "shape", "type", "T_frame_box", "T_camera_box", "half_extent_mm");
                    string key = r.ContainsKey("T_frame_box") ? "T_frame_box" : "T_camera_box";
                    Vec3d half = RecordingReader.Vec3FromJson(Required(r, "half_extent_mm"), "event.region.half_extent_mm");
                    if (!(half.X > 0 && half.Y > 0 && half.Z > 0)) throw new FormatException("event.region.half_extent_mm must be > 0");
                    return RoiMessage.Box(frame, RecordingReader.PoseFromJson(Required(r, key), "event.region." + key), half);
                }
                case "everywhere":
                case "none":
                    Keys(r, "event.region.", "shape", "type");
                    return RoiMessage.Clear(frame);
            }
            throw new FormatException("event.region.shape '" + shape + "' is not sphere, box or everywhere");
        }

        static RegionFrame Frame(string s)
        {
            if (s == "camera") return RegionFrame.Camera;
            if (s == "world") return RegionFrame.World;
            throw new FormatException("frame '" + s + "' is not camera or world");
        }

        static void Keys(Dictionary<string, object> o, string where, params string[] known)
        {
            foreach (string k in o.Keys)
                if (Array.IndexOf(known, k) < 0) throw new FormatException("unknown key '" + where + k + "'");
        }

        static object Required(Dictionary<string, object> o, string key)
        {
            object v;
            if (!o.TryGetValue(key, out v)) throw new FormatException("missing key '" + key + "'");
            return v;
        }

        static Dictionary<string, object> Object(Dictionary<string, object> o, string key)
        {
            var v = Required(o, key) as Dictionary<string, object>;
            if (v == null) throw new FormatException("'" + key + "' must be a JSON object");
            return v;
        }

        static string Text(Dictionary<string, object> o, string key, string where)
        {
            var v = Required(o, key) as string;
            if (v == null) throw new FormatException("'" + where + key + "' must be a string");
            return v;
        }

        static double Number(Dictionary<string, object> o, string key)
        {
            object v = Required(o, key);
            if (!(v is double)) throw new FormatException("'" + key + "' must be a number");
            return (double)v;
        }
    }
}
