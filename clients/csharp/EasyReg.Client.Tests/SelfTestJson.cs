// MiniJson: nested and escaped input, the depth limit, refusals, writing.
using System;
using System.Collections.Generic;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        static void JsonChecks()
        {
            string text = "{\"a\": [1, -2.5e3, {\"b\": \"q\\\"uote\\\\ back\\/slash \\u00e9\\n\\t\"}], \"c\": true, \"d\": null, \"e\": false,\n" +
                          " \"f\": {\"g\": {\"h\": []}}, \"emoji\": \"\\ud83d\\ude00\", \"raw\": \"ü\", \"zero\": 0, \"frac\": 0.125}";
            Dictionary<string, object> o = MiniJson.ParseObject(text);
            var a = (List<object>)o["a"];
            var inner = (Dictionary<string, object>)a[2];
            Check("json nested array/object values", a.Count == 3 && (double)a[0] == 1 && (double)a[1] == -2500 && (bool)o["c"] && o["d"] == null && !(bool)o["e"]);
            Check("json escapes: quote, backslash, slash, \\u00e9, newline, tab", (string)inner["b"] == "q\"uote\\ back/slash é\n\t", (string)inner["b"]);
            Check("json surrogate pair escape", (string)o["emoji"] == "\U0001F600");
            Check("json raw non-ASCII", (string)o["raw"] == "ü");
            Check("json deep empty array", ((List<object>)((Dictionary<string, object>)((Dictionary<string, object>)o["f"])["g"])["h"]).Count == 0);
            Check("json numbers 0 and 0.125", (double)o["zero"] == 0 && (double)o["frac"] == 0.125);

            string deep64 = new string('[', 64) + new string(']', 64);
            string deep65 = new string('[', 65) + new string(']', 65);
            bool ok64;
            try { MiniJson.Parse(deep64); ok64 = true; } catch (FormatException) { ok64 = false; }
            Check("json depth 64 accepted", ok64);
            Throws<FormatException>("json depth 65 refused", () => MiniJson.Parse(deep65));
            Throws<FormatException>("json depth 100000 refused without a stack overflow", () => MiniJson.Parse(new string('[', 100000)));
            Throws<FormatException>("json objects deeper than 64 refused", () => MiniJson.Parse(new System.Text.StringBuilder().Insert(0, "{\"k\":", 65).ToString() + "1" + new string('}', 65)));

            foreach (string bad in new[] { "", "{", "[1,]", "{\"a\":1,}", "01", "1.", "-", "1e", "\"\\x\"", "\"abc", "1 2", "{\"a\" 1}", "tru", "nul", "{a:1}", "[1 2]", "\"\\u12G4\"", "\"tab\there\"", "NaN" })
                Throws<FormatException>("json refuses " + MiniJson.Serialize(bad), () => MiniJson.Parse(bad));

            var round = new Dictionary<string, object> { { "s", "a\"b\\c\n\u0001" }, { "n", 1.0 / 3 }, { "l", new List<object> { 1.0, "x", null, true } }, { "i", 42L } };
            string written = MiniJson.Serialize(round);
            Dictionary<string, object> back = MiniJson.ParseObject(written);
            Check("json write then parse round trip", (string)back["s"] == "a\"b\\c\n\u0001" && (double)back["n"] == 1.0 / 3 && ((List<object>)back["l"]).Count == 4 && (double)back["i"] == 42, written);
            Check("json writes non-finite numbers as null", MiniJson.Serialize(new[] { double.NaN, 1.5 }) == "[null,1.5]");
        }
    }
}
