// A small strict JSON parser and writer: objects → Dictionary<string, object>, arrays →
// List<object>, numbers → double, strings, bools, null. Enough for STATUS and test files, with
// no dependency (Unity and UWP apps take this library as source).
using System;
using System.Collections;
using System.Collections.Generic;
using System.Globalization;
using System.Text;

namespace EasyReg.Client
{
    public static class MiniJson
    {
        /// <summary>Deepest nesting of arrays/objects accepted; deeper input is refused, not recursed into.</summary>
        public const int MaxDepth = 64;

        /// <summary>Parses one JSON value (whitespace around it allowed). Throws FormatException with the position.</summary>
        public static object Parse(string json)
        {
            if (json == null) throw new FormatException("JSON: null input");
            var p = new Parser(json);
            p.SkipWhitespace();
            object v = p.Value(0);
            p.SkipWhitespace();
            if (!p.AtEnd) throw p.Error("unexpected text after the value");
            return v;
        }

        public static Dictionary<string, object> ParseObject(string json)
        {
            var o = Parse(json) as Dictionary<string, object>;
            if (o == null) throw new FormatException("JSON: expected an object");
            return o;
        }

        sealed class Parser
        {
            readonly string s;
            int i;

            public Parser(string s) { this.s = s; }

            public bool AtEnd { get { return i >= s.Length; } }

            public FormatException Error(string what)
            {
                return new FormatException("JSON: " + what + " at character " + i);
            }

            public void SkipWhitespace()
            {
                while (i < s.Length && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) i++;
            }

            public object Value(int depth)
            {
                if (AtEnd) throw Error("unexpected end of input");
                char c = s[i];
                switch (c)
                {
                    case '{': return Object(depth + 1);
                    case '[': return Array(depth + 1);
                    case '"': return String();
                    case 't': Literal("true"); return true;
                    case 'f': Literal("false"); return false;
                    case 'n': Literal("null"); return null;
                }
                if (c == '-' || (c >= '0' && c <= '9')) return Number();
                throw Error("unexpected character '" + c + "'");
            }

            void Literal(string word)
            {
                if (string.CompareOrdinal(s, i, word, 0, word.Length) != 0) throw Error("invalid literal");
                i += word.Length;
            }

            Dictionary<string, object> Object(int depth)
            {
                if (depth > MaxDepth) throw Error("nesting deeper than " + MaxDepth);
                var o = new Dictionary<string, object>();
                i++;  // {
                SkipWhitespace();
                if (i < s.Length && s[i] == '}') { i++; return o; }
                while (true)
                {
                    SkipWhitespace();
                    if (AtEnd || s[i] != '"') throw Error("expected a string key");
                    string key = String();
                    SkipWhitespace();
                    if (AtEnd || s[i] != ':') throw Error("expected ':'");
                    i++;
                    SkipWhitespace();
                    o[key] = Value(depth);   // a repeated key: the last one wins, as in most parsers
                    SkipWhitespace();
                    if (AtEnd) throw Error("unterminated object");
                    if (s[i] == ',') { i++; continue; }
                    if (s[i] == '}') { i++; return o; }
                    throw Error("expected ',' or '}'");
                }
            }

            List<object> Array(int depth)
            {
                if (depth > MaxDepth) throw Error("nesting deeper than " + MaxDepth);
                var a = new List<object>();
                i++;  // [
                SkipWhitespace();
                if (i < s.Length && s[i] == ']') { i++; return a; }
                while (true)
                {
                    SkipWhitespace();
                    a.Add(Value(depth));
                    SkipWhitespace();
                    if (AtEnd) throw Error("unterminated array");
                    if (s[i] == ',') { i++; continue; }
                    if (s[i] == ']') { i++; return a; }
                    throw Error("expected ',' or ']'");
                }
            }

            string String()
            {
                i++;  // opening quote
                var sb = new StringBuilder();
                while (true)
                {
                    if (AtEnd) throw Error("unterminated string");
                    char c = s[i++];
                    if (c == '"') return sb.ToString();
                    if (c < 0x20) throw Error("control character in a string");
                    if (c != '\\') { sb.Append(c); continue; }
                    if (AtEnd) throw Error("unterminated escape");
                    char e = s[i++];
                    switch (e)
                    {
                        case '"': sb.Append('"'); break;
                        case '\\': sb.Append('\\'); break;
                        case '/': sb.Append('/'); break;
                        case 'b': sb.Append('\b'); break;
                        case 'f': sb.Append('\f'); break;
                        case 'n': sb.Append('\n'); break;
                        case 'r': sb.Append('\r'); break;
                        case 't': sb.Append('\t'); break;
                        case 'u':
                        {
                            if (i + 4 > s.Length) throw Error("truncated \\u escape");
                            int code;
                            if (!int.TryParse(s.Substring(i, 4), NumberStyles.AllowHexSpecifier, CultureInfo.InvariantCulture, out code))
                                throw Error("invalid \\u escape");
                            i += 4;
                            sb.Append((char)code);   // surrogate pairs arrive as two escapes and join in UTF-16
                            break;
                        }
                        default: throw Error("invalid escape '\\" + e + "'");
                    }
                }
            }

            double Number()
            {
                int begin = i;
                if (s[i] == '-') i++;
                if (AtEnd) throw Error("truncated number");
                if (s[i] == '0') i++;
                else if (s[i] >= '1' && s[i] <= '9') { while (i < s.Length && s[i] >= '0' && s[i] <= '9') i++; }
                else throw Error("invalid number");
                if (i < s.Length && s[i] == '.')
                {
                    i++;
                    int digits = i;
                    while (i < s.Length && s[i] >= '0' && s[i] <= '9') i++;
                    if (i == digits) throw Error("invalid number (no digits after '.')");
                }
                if (i < s.Length && (s[i] == 'e' || s[i] == 'E'))
                {
                    i++;
                    if (i < s.Length && (s[i] == '+' || s[i] == '-')) i++;
                    int digits = i;
                    while (i < s.Length && s[i] >= '0' && s[i] <= '9') i++;
                    if (i == digits) throw Error("invalid number (no exponent digits)");
                }
                double v;
                if (!double.TryParse(s.Substring(begin, i - begin), NumberStyles.Float, CultureInfo.InvariantCulture, out v))
                    throw Error("invalid number");
                return v;
            }
        }

        // ---- writing -------------------------------------------------------------------------

        /// <summary>
        /// Compact JSON of dictionaries (string keys), lists/arrays, strings, bools, null and numbers
        /// (doubles round-trip with "R"; non-finite numbers become null, which JSON has no other way to say).
        /// </summary>
        public static string Serialize(object value)
        {
            var sb = new StringBuilder();
            Write(sb, value, 0);
            return sb.ToString();
        }

        static void Write(StringBuilder sb, object v, int depth)
        {
            if (depth > MaxDepth) throw new ArgumentException("JSON nesting deeper than " + MaxDepth);
            if (v == null) { sb.Append("null"); return; }
            if (v is RawJson) { sb.Append(((RawJson)v).Text); return; }
            if (v is string) { WriteString(sb, (string)v); return; }
            if (v is bool) { sb.Append((bool)v ? "true" : "false"); return; }
            if (v is double) { WriteNumber(sb, (double)v); return; }
            if (v is float) { WriteNumber(sb, (float)v); return; }
            if (v is int || v is long || v is uint || v is ulong || v is short || v is ushort || v is byte || v is sbyte)
            {
                sb.Append(Convert.ToString(v, CultureInfo.InvariantCulture));
                return;
            }
            if (v is decimal) { sb.Append(((decimal)v).ToString(CultureInfo.InvariantCulture)); return; }
            var dict = v as IDictionary;
            if (dict != null)
            {
                sb.Append('{');
                bool first = true;
                foreach (DictionaryEntry e in dict)
                {
                    if (!first) sb.Append(',');
                    first = false;
                    WriteString(sb, Convert.ToString(e.Key, CultureInfo.InvariantCulture));
                    sb.Append(':');
                    Write(sb, e.Value, depth + 1);
                }
                sb.Append('}');
                return;
            }
            var list = v as IEnumerable;
            if (list != null)
            {
                sb.Append('[');
                bool first = true;
                foreach (object e in list)
                {
                    if (!first) sb.Append(',');
                    first = false;
                    Write(sb, e, depth + 1);
                }
                sb.Append(']');
                return;
            }
            throw new ArgumentException("cannot write a " + v.GetType().Name + " as JSON");
        }

        static void WriteNumber(StringBuilder sb, double d)
        {
            if (double.IsNaN(d) || double.IsInfinity(d)) { sb.Append("null"); return; }
            sb.Append(d.ToString("R", CultureInfo.InvariantCulture));
        }

        public static void WriteString(StringBuilder sb, string s)
        {
            sb.Append('"');
            foreach (char c in s)
            {
                switch (c)
                {
                    case '"': sb.Append("\\\""); break;
                    case '\\': sb.Append("\\\\"); break;
                    case '\n': sb.Append("\\n"); break;
                    case '\r': sb.Append("\\r"); break;
                    case '\t': sb.Append("\\t"); break;
                    default:
                        if (c < 0x20) sb.Append("\\u").Append(((int)c).ToString("x4"));
                        else sb.Append(c);
                        break;
                }
            }
            sb.Append('"');
        }
    }

    /// <summary>Already-serialised JSON to embed as is (e.g. a STATUS object) when writing.</summary>
    public struct RawJson
    {
        public readonly string Text;
        public RawJson(string text) { Text = text; }
    }
}
