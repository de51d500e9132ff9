// CRC-32, IEEE 802.3 polynomial (reflected 0xEDB88320), as zlib's crc32 and Python's zlib.crc32.
namespace EasyReg.Client.Tests
{
    public static class Crc32
    {
        static readonly uint[] table = MakeTable();

        static uint[] MakeTable()
        {
            var t = new uint[256];
            for (uint n = 0; n < 256; n++)
            {
                uint c = n;
                for (int k = 0; k < 8; k++) c = (c & 1) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
                t[n] = c;
            }
            return t;
        }

        /// <summary>crc = the running value (0 to start), like zlib's crc32(crc, data, n).</summary>
        public static uint Compute(byte[] data, int offset, int count, uint crc = 0)
        {
            uint c = crc ^ 0xFFFFFFFFu;
            for (int i = offset; i < offset + count; i++) c = table[(c ^ data[i]) & 0xFF] ^ (c >> 8);
            return c ^ 0xFFFFFFFFu;
        }
    }
}
