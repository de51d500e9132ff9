// A scripted loopback server for the session self test: accepts connections and lets a test
// script read and write protocol messages on them.
using System;
using System.Net;
using System.Net.Sockets;
using System.Threading;

namespace EasyReg.Client.Tests
{
    public sealed class FakeServer : IDisposable
    {
        readonly TcpListener listener;

        public FakeServer()
        {
            listener = new TcpListener(IPAddress.Loopback, 0);
            listener.Start();
        }

        public int Port { get { return ((IPEndPoint)listener.LocalEndpoint).Port; } }

        public Connection Accept(int timeoutMs = 5000)
        {
            IAsyncResult ar = listener.BeginAcceptTcpClient(null, null);
            if (!ar.AsyncWaitHandle.WaitOne(timeoutMs)) throw new TimeoutException("no connection within " + timeoutMs + " ms");
            return new Connection(listener.EndAcceptTcpClient(ar));
        }

        /// <summary>Runs a server script on a thread; Join() rethrows what it threw.</summary>
        public static ScriptThread Run(Action script)
        {
            var t = new ScriptThread(script);
            t.Start();
            return t;
        }

        public void Dispose() { listener.Stop(); }

        public sealed class ScriptThread
        {
            readonly Thread thread;
            Exception error;

            public ScriptThread(Action script)
            {
                thread = new Thread(() => { try { script(); } catch (Exception e) { error = e; } }) { IsBackground = true };
            }

            public void Start() { thread.Start(); }

            public Exception Join(int timeoutMs = 10000)
            {
                if (!thread.Join(timeoutMs)) return new TimeoutException("server script still running");
                return error;
            }
        }

        public sealed class Connection : IDisposable
        {
            readonly TcpClient client;
            readonly NetworkStream stream;
            readonly StreamDecoder decoder = new StreamDecoder();
            readonly byte[] buffer = new byte[65536];
            uint sequence;

            public Connection(TcpClient client)
            {
                this.client = client;
                client.NoDelay = true;
                client.ReceiveTimeout = 5000;
                stream = client.GetStream();
            }

            public DecodedMessage Read()
            {
                DecodedMessage m;
                while (!decoder.TryNext(out m))
                {
                    int n = stream.Read(buffer, 0, buffer.Length);
                    if (n <= 0) throw new System.IO.EndOfStreamException("client closed the connection");
                    decoder.Feed(buffer, 0, n);
                }
                return m;
            }

            /// <summary>Reads until a message of this type, answering PINGs on the way.</summary>
            public T ReadUntil<T>() where T : Message
            {
                while (true)
                {
                    DecodedMessage m = Read();
                    if (m.Message is T) return (T)m.Message;
                    var ping = m.Message as Ping;
                    if (ping != null) Send(new Pong { ClientTicks = ping.ClientTicks, ServerTicks = 1 });
                }
            }

            public void Send(Message m)
            {
                byte[] b = MessageCodec.Encode(m, sequence++);
                stream.Write(b, 0, b.Length);
            }

            public void SendRaw(byte[] b) { stream.Write(b, 0, b.Length); }

            public void Dispose() { client.Close(); }
        }
    }
}
