// Command-line options: --name value pairs and --flags, every option checked against what the
// mode takes so a typo is a usage error (exit 2) rather than silently ignored.
using System;
using System.Collections.Generic;
using System.Globalization;

namespace EasyReg.Client.Tests
{
    public sealed class UsageException : Exception
    {
        public UsageException(string message) : base(message) { }
    }

    public sealed class Args
    {
        readonly List<KeyValuePair<string, string>> items = new List<KeyValuePair<string, string>>();
        readonly HashSet<int> used = new HashSet<int>();

        public Args(string[] argv, int start)
        {
            for (int i = start; i < argv.Length; i++)
            {
                string a = argv[i];
                if (!a.StartsWith("--", StringComparison.Ordinal) || a.Length < 3) throw new UsageException("unexpected argument '" + a + "'");
                string value = null;
                int eq = a.IndexOf('=');
                if (eq > 0) { value = a.Substring(eq + 1); a = a.Substring(0, eq); }
                else if (i + 1 < argv.Length && !argv[i + 1].StartsWith("--", StringComparison.Ordinal)) value = argv[++i];
                items.Add(new KeyValuePair<string, string>(a, value));
            }
        }

        public bool Flag(string name)
        {
            bool found = false;
            for (int i = 0; i < items.Count; i++)
                if (items[i].Key == name)
                {
                    if (items[i].Value != null) throw new UsageException(name + " takes no value");
                    used.Add(i);
                    found = true;
                }
            return found;
        }

        public List<string> All(string name)
        {
            var values = new List<string>();
            for (int i = 0; i < items.Count; i++)
                if (items[i].Key == name)
                {
                    if (items[i].Value == null) throw new UsageException(name + " needs a value");
                    used.Add(i);
                    values.Add(items[i].Value);
                }
            return values;
        }

        public string Get(string name, string fallback = null)
        {
            List<string> v = All(name);
            if (v.Count > 1) throw new UsageException(name + " given twice");
            return v.Count == 1 ? v[0] : fallback;
        }

        public string Require(string name)
        {
            string v = Get(name);
            if (v == null) throw new UsageException("missing " + name);
            return v;
        }

        public double Number(string name, double fallback)
        {
            string v = Get(name);
            if (v == null) return fallback;
            double d;
            if (!double.TryParse(v, NumberStyles.Float, CultureInfo.InvariantCulture, out d) || double.IsNaN(d) || double.IsInfinity(d))
                throw new UsageException(name + " must be a number, not '" + v + "'");
            return d;
        }

        public int Port(string name)
        {
            string v = Require(name);
            int p;
            if (!int.TryParse(v, NumberStyles.None, CultureInfo.InvariantCulture, out p) || p < 1 || p > 65535)
                throw new UsageException(name + " must be a port number 1-65535, not '" + v + "'");
            return p;
        }

        /// <summary>Every option must have been asked for by the mode.</summary>
        public void Finish()
        {
            for (int i = 0; i < items.Count; i++)
                if (!used.Contains(i)) throw new UsageException("unknown option " + items[i].Key);
        }
    }
}
