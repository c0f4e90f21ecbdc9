#include "io/hdf5/fast_deflate.h"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <vector>

namespace motionmill::io::h5 {

namespace {

static_assert(std::endian::native == std::endian::little,
              "fast_deflate writes its bit buffer little-endian");

// RFC 1951 limits.
constexpr std::size_t kWindow = 32768;
constexpr std::size_t kMinMatch = 4;  // our hash covers 4 bytes (deflate allows 3)
constexpr std::size_t kMaxMatch = 258;
constexpr std::size_t kMaxStored = 65535;
constexpr int kNumLitLen = 286;
constexpr int kNumDist = 30;
constexpr int kNumCodeLen = 19;
constexpr int kEndOfBlock = 256;

// 2^13 four-byte entries: the 32 KiB table stays in the L1 data cache. On archive chunks
// (shuffled rotations and positions) 2^15 entries compress 0.5% better and run at half
// the speed.
constexpr int kHashBits = 13;
// A block ends after this many sequences, so a block's codes follow its data.
constexpr std::size_t kMaxSequences = 1u << 15;

std::uint32_t load32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
std::uint64_t load64(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

std::uint32_t hash4(std::uint32_t v) { return (v * 2654435761u) >> (32 - kHashBits); }

// Length of the common prefix of a and b, at most `limit` bytes.
std::size_t match_length(const std::uint8_t* a, const std::uint8_t* b, std::size_t limit) {
  std::size_t n = 0;
  while (n + 8 <= limit) {
    const std::uint64_t x = load64(a + n) ^ load64(b + n);
    if (x != 0) return n + static_cast<std::size_t>(std::countr_zero(x) >> 3);
    n += 8;
  }
  while (n < limit && a[n] == b[n]) ++n;
  return n;
}

// Length symbol (257..285) and its extra bits for a match length 3..258 (RFC 1951 3.2.5).
struct LengthCode {
  std::uint16_t symbol;
  std::uint8_t extra_bits;
  std::uint8_t extra_value;
};
constexpr LengthCode length_code(unsigned length) {
  const unsigned x = length - 3;
  if (length == 258) return {285, 0, 0};
  if (x < 8) return {static_cast<std::uint16_t>(257 + x), 0, 0};
  const unsigned nb = static_cast<unsigned>(std::bit_width(x)) - 1;  // 3..7
  return {static_cast<std::uint16_t>(257 + 4 * (nb - 1) + ((x >> (nb - 2)) & 3)),
          static_cast<std::uint8_t>(nb - 2), static_cast<std::uint8_t>(x & ((1u << (nb - 2)) - 1))};
}
constexpr std::array<LengthCode, 259> make_length_table() {
  std::array<LengthCode, 259> t{};
  for (unsigned len = 3; len <= 258; ++len) t[len] = length_code(len);
  return t;
}
constexpr std::array<LengthCode, 259> kLengthTable = make_length_table();

struct DistanceCode {
  unsigned symbol;
  unsigned extra_bits;
  unsigned extra_value;
};
DistanceCode distance_code(unsigned distance) {  // 1..32768
  const unsigned x = distance - 1;
  if (x < 4) return {x, 0, 0};
  const unsigned nb = static_cast<unsigned>(std::bit_width(x)) - 1;  // 2..14
  return {2 * nb + ((x >> (nb - 1)) & 1), nb - 1, x & ((1u << (nb - 1)) - 1)};
}
constexpr unsigned distance_extra_bits(int symbol) {
  return symbol < 4 ? 0 : static_cast<unsigned>(symbol / 2 - 1);
}
constexpr unsigned length_extra_bits(int symbol) {
  return (symbol < 265 || symbol == 285) ? 0 : static_cast<unsigned>((symbol - 261) / 4);
}

// `literals` bytes copied as they are, then a match of `length` bytes (0: none) at
// `distance` back.
struct Sequence {
  std::uint32_t literals;
  std::uint16_t length;
  std::uint16_t distance;
};

// LSB-first bit writer (deflate's bit order). put() needs count + n <= 64; flush() after
// at most 56 bits. Writes 8 bytes at a time, so `out` needs 8 bytes of slack.
struct BitWriter {
  std::uint8_t* out;
  std::uint64_t buf = 0;
  unsigned count = 0;

  void put(std::uint64_t bits, unsigned n) {
    buf |= bits << count;
    count += n;
  }
  void flush() {
    std::memcpy(out, &buf, 8);
    out += count >> 3;
    buf >>= (count & ~7u);
    count &= 7;
  }
  // Pads with zero bits to a byte boundary (the partial byte is already in memory).
  void align() {
    flush();
    if (count > 0) ++out;
    buf = 0;
    count = 0;
  }
};

unsigned reverse_bits(unsigned code, unsigned n) {
  unsigned r = 0;
  for (unsigned i = 0; i < n; ++i) r |= ((code >> i) & 1u) << (n - 1 - i);
  return r;
}

// Canonical codes (RFC 1951 3.2.2) for `lens`, bit-reversed for LSB-first output.
void canonical_codes(std::span<const std::uint8_t> lens, std::span<std::uint16_t> codes) {
  std::array<unsigned, 16> count{};
  for (const std::uint8_t l : lens) ++count[l];
  count[0] = 0;
  std::array<unsigned, 16> next{};
  unsigned code = 0;
  for (int bits = 1; bits < 16; ++bits) {
    code = (code + count[static_cast<std::size_t>(bits - 1)]) << 1;
    next[static_cast<std::size_t>(bits)] = code;
  }
  for (std::size_t s = 0; s < lens.size(); ++s) {
    const unsigned l = lens[s];
    if (l == 0) {
      codes[s] = 0;
      continue;
    }
    const unsigned c = next[l]++;
    codes[s] = static_cast<std::uint16_t>(reverse_bits(c, l));
  }
}

// Order in which the code-length code's lengths are sent (RFC 1951 3.2.7).
constexpr std::array<std::uint8_t, kNumCodeLen> kCodeLenOrder = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                                                 11, 4,  12, 3, 13, 2, 14, 1, 15};

// One symbol of the run-length coded code lengths: 0..15, or 16/17/18 with a repeat count.
struct HeaderSymbol {
  std::uint8_t symbol;
  std::uint8_t extra;
};
constexpr unsigned header_extra_bits(unsigned symbol) {
  return symbol == 16 ? 2 : symbol == 17 ? 3 : symbol == 18 ? 7 : 0;
}

// The Huffman codes of one dynamic block, its header, and its exact size in bits.
struct BlockCodes {
  std::array<std::uint8_t, kNumLitLen> lit_lens{};
  std::array<std::uint16_t, kNumLitLen> lit_codes{};
  std::array<std::uint8_t, kNumDist> dist_lens{};
  std::array<std::uint16_t, kNumDist> dist_codes{};
  std::array<std::uint8_t, kNumCodeLen> clen_lens{};
  std::array<std::uint16_t, kNumCodeLen> clen_codes{};
  std::array<HeaderSymbol, kNumLitLen + kNumDist> header{};
  std::size_t header_size = 0;
  int nlit = 0, ndist = 0, nclen = 0;
  std::uint64_t bits = 0;
};

// Gives a code at least two symbols (a one-symbol code is incomplete, which inflaters
// reject): the unused ones cost nothing in the data.
void ensure_two_symbols(std::span<std::uint32_t> freq) {
  auto used = std::count_if(freq.begin(), freq.end(), [](std::uint32_t f) { return f != 0; });
  for (std::size_t s = 0; used < 2; ++s) {
    if (freq[s] == 0) {
      freq[s] = 1;
      ++used;
    }
  }
}

int used_count(std::span<const std::uint8_t> lens, int minimum) {
  int n = static_cast<int>(lens.size());
  while (n > minimum && lens[static_cast<std::size_t>(n - 1)] == 0) --n;
  return n;
}

// The code lengths of both codes, run-length coded into header symbols (RFC 1951 3.2.7).
void run_length_code(BlockCodes& b) {
  std::array<std::uint8_t, kNumLitLen + kNumDist> lens{};
  const auto nlit = static_cast<std::size_t>(b.nlit);
  const auto total = nlit + static_cast<std::size_t>(b.ndist);
  std::copy_n(b.lit_lens.begin(), nlit, lens.begin());
  std::copy_n(b.dist_lens.begin(), b.ndist, lens.begin() + static_cast<std::ptrdiff_t>(nlit));
  std::size_t n = 0;
  auto emit = [&](unsigned symbol, unsigned extra) {
    b.header[n++] = {static_cast<std::uint8_t>(symbol), static_cast<std::uint8_t>(extra)};
  };
  for (std::size_t i = 0; i < total;) {
    const std::uint8_t v = lens[i];
    std::size_t run = 1;
    while (i + run < total && lens[i + run] == v) ++run;
    i += run;
    if (v == 0) {
      for (; run >= 11; run -= std::min<std::size_t>(run, 138))
        emit(18, static_cast<unsigned>(std::min<std::size_t>(run, 138) - 11));
      if (run >= 3) emit(17, static_cast<unsigned>(run - 3)), run = 0;
      for (; run > 0; --run) emit(0, 0);
    } else {
      emit(v, 0);
      for (--run; run >= 3; run -= std::min<std::size_t>(run, 6))
        emit(16, static_cast<unsigned>(std::min<std::size_t>(run, 6) - 3));
      for (; run > 0; --run) emit(v, 0);
    }
  }
  b.header_size = n;
}

// Codes for a block with these symbol counts (lit_freq without the end-of-block symbol).
void build_block_codes(const std::array<std::uint32_t, kNumLitLen>& lit_freq,
                       const std::array<std::uint32_t, kNumDist>& dist_freq, BlockCodes& b) {
  std::array<std::uint32_t, kNumLitLen> lf = lit_freq;
  lf[kEndOfBlock] = 1;
  ensure_two_symbols(lf);
  std::array<std::uint32_t, kNumDist> df = dist_freq;
  ensure_two_symbols(df);
  detail::huffman_code_lengths(lf, 15, b.lit_lens);
  detail::huffman_code_lengths(df, 15, b.dist_lens);
  canonical_codes(b.lit_lens, b.lit_codes);
  canonical_codes(b.dist_lens, b.dist_codes);
  b.nlit = used_count(b.lit_lens, 257);
  b.ndist = used_count(b.dist_lens, 1);
  run_length_code(b);

  std::array<std::uint32_t, kNumCodeLen> cf{};
  for (std::size_t i = 0; i < b.header_size; ++i) ++cf[b.header[i].symbol];
  ensure_two_symbols(cf);
  detail::huffman_code_lengths(cf, 7, b.clen_lens);
  canonical_codes(b.clen_lens, b.clen_codes);
  b.nclen = kNumCodeLen;
  while (b.nclen > 4 && b.clen_lens[kCodeLenOrder[static_cast<std::size_t>(b.nclen - 1)]] == 0)
    --b.nclen;

  std::uint64_t bits = 3 + 5 + 5 + 4 + 3 * static_cast<std::uint64_t>(b.nclen);
  for (std::size_t i = 0; i < b.header_size; ++i)
    bits += b.clen_lens[b.header[i].symbol] + header_extra_bits(b.header[i].symbol);
  for (int s = 0; s < kNumLitLen; ++s)
    bits += static_cast<std::uint64_t>(lit_freq[static_cast<std::size_t>(s)]) *
            (b.lit_lens[static_cast<std::size_t>(s)] + length_extra_bits(s));
  bits += b.lit_lens[kEndOfBlock];
  for (int d = 0; d < kNumDist; ++d)
    bits += static_cast<std::uint64_t>(dist_freq[static_cast<std::size_t>(d)]) *
            (b.dist_lens[static_cast<std::size_t>(d)] + distance_extra_bits(d));
  b.bits = bits;
}

// Upper bound, in bits, of `size` bytes as stored blocks (each: 3 header bits, at most 7
// bits of padding, LEN and NLEN, the bytes).
std::uint64_t stored_bits(std::size_t size) {
  const std::size_t pieces = std::max<std::size_t>(1, (size + kMaxStored - 1) / kMaxStored);
  return 8 * static_cast<std::uint64_t>(size) + 42 * static_cast<std::uint64_t>(pieces);
}

void write_stored(BitWriter& bw, const std::uint8_t* bytes, std::size_t size, bool final) {
  std::size_t done = 0;
  do {
    const std::size_t piece = std::min(size - done, kMaxStored);
    const bool last = done + piece == size;
    bw.put(final && last ? 1 : 0, 1);
    bw.put(0, 2);  // BTYPE 00: stored
    bw.align();
    const auto len = static_cast<std::uint16_t>(piece);
    const auto nlen = static_cast<std::uint16_t>(~len);
    const std::uint8_t head[4] = {
        static_cast<std::uint8_t>(len), static_cast<std::uint8_t>(len >> 8),
        static_cast<std::uint8_t>(nlen), static_cast<std::uint8_t>(nlen >> 8)};
    std::memcpy(bw.out, head, 4);
    if (piece > 0) std::memcpy(bw.out + 4, bytes + done, piece);
    bw.out += 4 + piece;
    done += piece;
  } while (done < size);
}

void write_dynamic(BitWriter& bw, const BlockCodes& b, const std::uint8_t* bytes,
                   std::span<const Sequence> sequences, bool final) {
  bw.put(final ? 1 : 0, 1);
  bw.put(2, 2);  // BTYPE 10: dynamic Huffman codes
  bw.put(static_cast<unsigned>(b.nlit - 257), 5);
  bw.put(static_cast<unsigned>(b.ndist - 1), 5);
  bw.put(static_cast<unsigned>(b.nclen - 4), 4);
  bw.flush();
  for (int i = 0; i < b.nclen; ++i) {
    bw.put(b.clen_lens[kCodeLenOrder[static_cast<std::size_t>(i)]], 3);
    bw.flush();
  }
  for (std::size_t i = 0; i < b.header_size; ++i) {
    const HeaderSymbol h = b.header[i];
    bw.put(b.clen_codes[h.symbol], b.clen_lens[h.symbol]);
    bw.put(h.extra, header_extra_bits(h.symbol));
    bw.flush();
  }
  for (const Sequence& s : sequences) {
    std::size_t k = 0;
    // Three literals of at most 15 bits fit the 64-bit buffer after a flush.
    for (; k + 3 <= s.literals; k += 3) {
      bw.put(b.lit_codes[bytes[k]], b.lit_lens[bytes[k]]);
      bw.put(b.lit_codes[bytes[k + 1]], b.lit_lens[bytes[k + 1]]);
      bw.put(b.lit_codes[bytes[k + 2]], b.lit_lens[bytes[k + 2]]);
      bw.flush();
    }
    for (; k < s.literals; ++k) {
      bw.put(b.lit_codes[bytes[k]], b.lit_lens[bytes[k]]);
      bw.flush();
    }
    bytes += s.literals;
    if (s.length == 0) continue;
    const LengthCode lc = kLengthTable[s.length];
    bw.put(b.lit_codes[lc.symbol], b.lit_lens[lc.symbol]);
    bw.put(lc.extra_value, lc.extra_bits);
    const DistanceCode dc = distance_code(s.distance);
    bw.put(b.dist_codes[dc.symbol], b.dist_lens[dc.symbol]);
    bw.put(dc.extra_value, dc.extra_bits);
    bw.flush();
    bytes += s.length;
  }
  bw.put(b.lit_codes[kEndOfBlock], b.lit_lens[kEndOfBlock]);
  bw.flush();
}

// One thread's working memory, reused from call to call (reset at each call).
struct Scratch {
  std::vector<std::uint32_t> table = std::vector<std::uint32_t>(std::size_t{1} << kHashBits);
  std::vector<Sequence> sequences = std::vector<Sequence>(kMaxSequences + 1);
  std::array<std::uint32_t, kNumLitLen> lit_freq{};
  std::array<std::uint32_t, kNumDist> dist_freq{};
  BlockCodes codes;
};

// Greedy matching from `pos` towards `end` (<= in_size): fills the scratch's sequences
// and symbol counts and returns where the block ends (end, or earlier when the sequence
// buffer is full).
std::size_t find_sequences(const std::uint8_t* in, std::size_t pos, std::size_t end, Scratch& s,
                           std::size_t& count) {
  s.lit_freq.fill(0);
  s.dist_freq.fill(0);
  std::uint32_t* table = s.table.data();
  Sequence* seq = s.sequences.data();
  std::size_t n = 0;
  std::size_t anchor = pos;  // first byte not yet in a sequence
  std::uint32_t* lit_freq = s.lit_freq.data();
  auto count_literals = [&](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to; ++k) ++lit_freq[in[k]];
  };
  while (pos + kMinMatch <= end && n < kMaxSequences) {
    const std::uint32_t v = load32(in + pos);
    std::uint32_t& slot = table[hash4(v)];
    const std::size_t candidate = slot;
    slot = static_cast<std::uint32_t>(pos);
    // candidate < pos always (the table holds earlier positions); distance 1..32768.
    if (pos - candidate - 1 < kWindow && load32(in + candidate) == v) {
      const std::size_t limit = std::min(kMaxMatch, end - pos);
      const std::size_t length = kMinMatch + match_length(in + candidate + kMinMatch,
                                                          in + pos + kMinMatch, limit - kMinMatch);
      count_literals(anchor, pos);
      ++lit_freq[kLengthTable[length].symbol];
      ++s.dist_freq[distance_code(static_cast<unsigned>(pos - candidate)).symbol];
      seq[n++] = {static_cast<std::uint32_t>(pos - anchor), static_cast<std::uint16_t>(length),
                  static_cast<std::uint16_t>(pos - candidate)};
      // Every position inside the match goes into the table too: the next match often
      // starts in the bytes just matched (archive chunks: 1.4% smaller, no slower measured).
      for (std::size_t k = pos + 1; k < pos + length && k + 4 <= end; ++k)
        table[hash4(load32(in + k))] = static_cast<std::uint32_t>(k);
      pos += length;
      anchor = pos;
    } else {
      ++pos;
    }
  }
  if (pos + kMinMatch > end) pos = end;  // the last 3 bytes are literals
  if (pos > anchor) {
    count_literals(anchor, pos);
    seq[n++] = {static_cast<std::uint32_t>(pos - anchor), 0, 0};
  }
  count = n;
  return pos;
}

Scratch& thread_scratch() {
  thread_local Scratch scratch;
  return scratch;
}

std::size_t max_blocks(std::size_t in_size, std::size_t segment) {
  const std::size_t segments = segment == 0 ? 1 : in_size / segment + 1;
  // A block cut by the sequence limit holds kMaxSequences matches of >= kMinMatch bytes.
  return segments + in_size / (kMaxSequences * kMinMatch) + 1;
}

}  // namespace

namespace detail {

void huffman_code_lengths(std::span<const std::uint32_t> freq, int max_len,
                          std::span<std::uint8_t> lens) {
  constexpr std::size_t kMaxSymbols = 288;
  const std::size_t n = std::min(freq.size(), kMaxSymbols);
  std::array<std::uint32_t, kMaxSymbols> f{};
  std::copy_n(freq.begin(), n, f.begin());
  std::fill(lens.begin(), lens.end(), std::uint8_t{0});
  std::array<std::uint16_t, kMaxSymbols> symbols{};
  std::array<std::uint64_t, 2 * kMaxSymbols> weight{};
  std::array<std::uint16_t, 2 * kMaxSymbols> parent{};
  std::array<std::uint8_t, 2 * kMaxSymbols> depth{};
  for (;;) {
    std::size_t m = 0;
    for (std::size_t s = 0; s < n; ++s)
      if (f[s] != 0) symbols[m++] = static_cast<std::uint16_t>(s);
    if (m == 0) return;
    if (m == 1) {
      lens[symbols[0]] = 1;
      return;
    }
    // Leaves in ascending weight (ties by symbol, so the code is a function of freq).
    std::sort(symbols.begin(), symbols.begin() + static_cast<std::ptrdiff_t>(m),
              [&](std::uint16_t a, std::uint16_t b) { return f[a] != f[b] ? f[a] < f[b] : a < b; });
    for (std::size_t i = 0; i < m; ++i) weight[i] = f[symbols[i]];
    // Two-queue Huffman: leaves and merged nodes both come out in ascending weight.
    std::size_t leaf = 0, node = m, next = m;
    auto take = [&] {
      return (leaf < m && (node >= next || weight[leaf] <= weight[node])) ? leaf++ : node++;
    };
    for (std::size_t k = 0; k + 1 < m; ++k) {
      const std::size_t a = take();
      const std::size_t b = take();
      weight[next] = weight[a] + weight[b];
      parent[a] = parent[b] = static_cast<std::uint16_t>(next);
      ++next;
    }
    const std::size_t root = 2 * m - 2;
    depth[root] = 0;
    int deepest = 0;
    for (std::size_t i = root; i-- > 0;) {
      depth[i] = static_cast<std::uint8_t>(depth[parent[i]] + 1);
      if (i < m) deepest = std::max<int>(deepest, depth[i]);
    }
    if (deepest <= max_len) {
      for (std::size_t i = 0; i < m; ++i) lens[symbols[i]] = depth[i];
      return;
    }
    for (std::size_t s = 0; s < n; ++s)
      if (f[s] != 0) f[s] = std::max<std::uint32_t>(1, f[s] >> 1);
  }
}

}  // namespace detail

std::size_t fast_zlib_bound(std::size_t in_size, std::size_t segment) {
  const std::size_t pieces = in_size / kMaxStored + max_blocks(in_size, segment);
  return 2 + in_size + 6 * pieces + 4 + 8;
}

// Aligned to a cache line: its match loop's speed moved by 7% with where the linker put
// it (a level-1 job's write stage 2.54-2.57 s at a 64-byte boundary, 2.59-2.61 s at 16
// bytes past one, 2.63 s at 32, 2.73-2.77 s at 48, in binaries that differed only in the
// archive writer's file settings).
[[gnu::aligned(64)]] std::size_t fast_zlib_compress(std::span<const std::uint8_t> in, std::size_t segment,
                                                    std::uint8_t* out) {
  Scratch& s = thread_scratch();
  const std::uint8_t* src = in.data();
  const std::size_t size = in.size();
  out[0] = 0x78;  // CMF: deflate, 32 KiB window
  out[1] = 0x01;  // FLG: no dictionary, "fastest" level, check bits for 0x7801 % 31 == 0
  BitWriter bw{out + 2};
  std::fill(s.table.begin(), s.table.end(), 0u);
  if (size == 0) write_stored(bw, src, 0, true);
  for (std::size_t pos = 0; pos < size;) {
    const std::size_t segment_end =
        segment == 0 ? size : std::min(size, (pos / segment + 1) * segment);
    const std::size_t start = pos;
    std::size_t count = 0;
    pos = find_sequences(src, pos, segment_end, s, count);
    const bool final = pos == size;
    build_block_codes(s.lit_freq, s.dist_freq, s.codes);
    if (s.codes.bits < stored_bits(pos - start))
      write_dynamic(bw, s.codes, src + start, std::span(s.sequences.data(), count), final);
    else
      write_stored(bw, src + start, pos - start, final);
  }
  bw.align();
  const std::uint32_t adler = libdeflate_adler32(1, src, size);
  const std::uint8_t trailer[4] = {
      static_cast<std::uint8_t>(adler >> 24), static_cast<std::uint8_t>(adler >> 16),
      static_cast<std::uint8_t>(adler >> 8), static_cast<std::uint8_t>(adler)};
  std::memcpy(bw.out, trailer, 4);
  return static_cast<std::size_t>(bw.out + 4 - out);
}

}  // namespace motionmill::io::h5
