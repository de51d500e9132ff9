// Splits a byte stream into messages. The header is checked as soon as its 16 bytes are in, so
// a stream that is not EasyREG (or promises a huge payload) is refused before it is buffered.
using System;

namespace EasyReg.Client
{
    public sealed class StreamDecoder
    {
        byte[] buffer = new byte[64 * 1024];
        int start;   // first unconsumed byte
        int end;     // one past the last byte fed
        bool haveHeader;
        MessageCodec.Header header;
        bool failed;

        /// <summary>Bytes fed but not yet returned as messages.</summary>
        public int PendingBytes { get { return end - start; } }

        public void Feed(byte[] data, int offset, int count)
        {
            if (count < 0 || offset < 0 || offset + count > data.Length) throw new ArgumentOutOfRangeException("count");
            if (count == 0) return;
            if (start == end) { start = 0; end = 0; }
            if (buffer.Length - end < count)
            {
                int pending = end - start;
                // Compact first; grow only when the pending bytes plus the new ones don't fit.
                if (buffer.Length < pending + count)
                {
                    var bigger = new byte[Math.Max(pending + count, 2 * buffer.Length)];
                    Buffer.BlockCopy(buffer, start, bigger, 0, pending);
                    buffer = bigger;
                }
                else
                {
                    Buffer.BlockCopy(buffer, start, buffer, 0, pending);
                }
                start = 0;
                end = pending;
            }
            Buffer.BlockCopy(data, offset, buffer, end, count);
            end += count;
        }

        /// <summary>
        /// The next complete message, or false if more bytes are needed. Throws ProtocolException
        /// for a bad header or payload; the stream cannot be resynchronised after that (close it).
        /// </summary>
        public bool TryNext(out DecodedMessage message)
        {
            message = default(DecodedMessage);
            if (failed) throw new InvalidOperationException("the stream failed to decode earlier; close the connection");
            try
            {
                if (!haveHeader)
                {
                    if (end - start < Protocol.HeaderBytes) return false;
                    header = MessageCodec.DecodeHeader(buffer, start);
                    haveHeader = true;
                    start += Protocol.HeaderBytes;
                }
                if (end - start < header.PayloadBytes) return false;
                int n = (int)header.PayloadBytes;
                haveHeader = false;
                int at = start;
                start += n;
                message.Type = header.Type;
                message.Sequence = header.Sequence;
                message.Message = MessageCodec.Decode(header.Type, buffer, at, n);
                return true;
            }
            catch (ProtocolException)
            {
                failed = true;
                throw;
            }
        }
    }
}
