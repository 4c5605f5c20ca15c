#pragma once
/// \file
/// Frames for a controller's serial link (host and target code; no heap,
/// no exceptions, bounded loops), as the processor-in-the-loop run uses
/// them between `tendon-sim pil` and its target (docs/firmware.md,
/// "Processor in the loop"). Target tendon::pil, apart from the real-time
/// core: an image that links tendon::tendon alone holds none of it.
///
/// A frame on the wire is COBS(payload ++ crc) ++ 0x00: consistent-overhead
/// byte stuffing removes every zero byte from the frame, so a zero always
/// ends one and a receiver finds the next frame after any corruption. The
/// CRC is CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, no
/// reflection, no final XOR; its check value over "123456789" is 0x29B1),
/// sent low byte first. Payload fields are little-endian; a float is its
/// IEEE 754 bit pattern, so values cross the link exactly.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace tendon::pil::link {

namespace detail {
/// The CRC's table, one entry per byte value, built at compile time.
struct Crc16Table {
  std::uint16_t v[256];
  constexpr Crc16Table() noexcept : v() {
    for (std::uint32_t b = 0; b < 256; ++b) {
      std::uint32_t c = b << 8;
      for (int bit = 0; bit < 8; ++bit) c = (c & 0x8000u) != 0 ? (c << 1) ^ 0x1021u : c << 1;
      v[b] = static_cast<std::uint16_t>(c & 0xFFFFu);
    }
  }
};
inline constexpr Crc16Table kCrc16Table{};
}  // namespace detail

/// CRC-16/CCITT-FALSE of `n` bytes, continuing from `crc` (a table of
/// 512 bytes: a few instructions per byte instead of a loop of eight).
constexpr std::uint16_t crc16(const std::uint8_t* data, std::size_t n, std::uint16_t crc = 0xFFFFu) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    const auto index = static_cast<std::uint32_t>((static_cast<std::uint32_t>(crc) >> 8) ^ data[i]) & 0xFFu;
    crc = static_cast<std::uint16_t>((static_cast<std::uint32_t>(crc) << 8) ^ detail::kCrc16Table.v[index]);
  }
  return crc;
}

/// The most bytes COBS makes of `n`: one code byte per 254 data bytes, and one to start.
constexpr std::size_t cobs_max_encoded(std::size_t n) noexcept { return n + n / 254 + 1; }

/// COBS-encodes `n` bytes into `out` (room for cobs_max_encoded(n)); no
/// zero byte in the result, no delimiter appended. \return its length
inline std::size_t cobs_encode(const std::uint8_t* in, std::size_t n, std::uint8_t* out) noexcept {
  std::size_t code_at = 0, w = 1;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
      continue;
    }
    out[w++] = in[i];
    if (++code == 0xFF) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
    }
  }
  out[code_at] = code;
  return w;
}

/// Decodes `n` COBS bytes (no delimiter) into `out` (room for `cap`).
/// \return the decoded length, or -1 if the bytes are not COBS (a zero, a
/// code past the end) or do not fit
inline int cobs_decode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap) noexcept {
  std::size_t r = 0, w = 0;
  while (r < n) {
    const std::uint8_t code = in[r++];
    if (code == 0 || r + code - 1u > n) return -1;
    for (std::uint8_t k = 1; k < code; ++k) {
      if (in[r] == 0 || w >= cap) return -1;
      out[w++] = in[r++];
    }
    if (code != 0xFF && r < n) {
      if (w >= cap) return -1;
      out[w++] = 0;
    }
  }
  return static_cast<int>(w);
}

/// Largest payload a frame carries [bytes].
inline constexpr std::size_t kMaxPayload = 264;
/// Largest frame on the wire, its delimiter included [bytes].
inline constexpr std::size_t kMaxFrame = cobs_max_encoded(kMaxPayload + 2) + 1;

/// Writes payload ++ crc as one frame (delimiter included) into `out` (room
/// for kMaxFrame). \return its length, 0 if the payload is too long
inline std::size_t encode_frame(const std::uint8_t* payload, std::size_t n, std::uint8_t* out) noexcept {
  if (n > kMaxPayload) return 0;
  std::uint8_t raw[kMaxPayload + 2];
  std::memcpy(raw, payload, n);
  const std::uint16_t crc = crc16(payload, n);
  raw[n] = static_cast<std::uint8_t>(crc & 0xFFu);
  raw[n + 1] = static_cast<std::uint8_t>(crc >> 8);
  const std::size_t m = cobs_encode(raw, n + 2, out);
  out[m] = 0;
  return m + 1;
}

/// What a receiver made of the bytes up to a delimiter.
enum class FrameStatus : std::uint8_t {
  ok,        ///< a payload whose CRC matched
  corrupt,   ///< not COBS, too short, or its CRC did not match
  overflow,  ///< longer than kMaxFrame before its delimiter
};

/// Collects bytes until a delimiter and checks the frame; one per link end.
class FrameReceiver {
 public:
  /// Takes one byte. \return true when it ended a frame: then status() and
  /// payload() describe it (until the next byte)
  bool push(std::uint8_t byte) noexcept {
    if (byte != 0) {
      if (fill_ < sizeof(buf_)) {
        buf_[fill_] = byte;
      }
      if (fill_ <= sizeof(buf_)) ++fill_;  // one past the buffer marks an overflow
      return false;
    }
    const std::size_t n = fill_;
    fill_ = 0;
    if (n == 0) return false;  // a delimiter alone (an idle line) ends nothing
    if (n > sizeof(buf_)) {
      status_ = FrameStatus::overflow;
      length_ = 0;
      return true;
    }
    const int m = cobs_decode(buf_, n, payload_, sizeof(payload_));
    if (m < 3) {
      status_ = FrameStatus::corrupt;
      length_ = 0;
      return true;
    }
    const auto len = static_cast<std::size_t>(m) - 2;
    const auto got = static_cast<std::uint16_t>(payload_[len] | (payload_[len + 1] << 8));
    status_ = crc16(payload_, len) == got ? FrameStatus::ok : FrameStatus::corrupt;
    length_ = status_ == FrameStatus::ok ? len : 0;
    return true;
  }

  FrameStatus status() const noexcept { return status_; }
  const std::uint8_t* payload() const noexcept { return payload_; }
  std::size_t length() const noexcept { return length_; }

 private:
  std::uint8_t buf_[kMaxFrame];
  std::uint8_t payload_[kMaxPayload + 2];
  std::size_t fill_ = 0, length_ = 0;
  FrameStatus status_ = FrameStatus::corrupt;
};

/// Appends little-endian fields to a payload buffer (bounded by kMaxPayload).
class Writer {
 public:
  explicit Writer(std::uint8_t* buf) noexcept : buf_(buf) {}
  void u8(std::uint8_t v) noexcept {
    if (n_ < kMaxPayload) buf_[n_] = v;
    ++n_;
  }
  void u32(std::uint32_t v) noexcept {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void f32(float v) noexcept {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, 4);
    u32(bits);
  }
  /// The field calls of a message's layout (protocol.hpp): the same
  /// layout function writes with a Writer and reads with a Reader.
  void field(std::uint8_t v) noexcept { u8(v); }
  void field(std::uint32_t v) noexcept { u32(v); }
  void field(float v) noexcept { f32(v); }
  template <class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
  void field(E v) noexcept {
    u8(static_cast<std::uint8_t>(v));
  }
  template <class... T>
  void fields(const T&... v) noexcept {
    (field(v), ...);
  }
  template <class T>
  void array(const T* v, int count) noexcept {
    for (int i = 0; i < count; ++i) field(v[i]);
  }
  /// A layout met a value it cannot carry: what was written so far stays
  /// (the reader refuses it).
  void fail() noexcept {}
  /// Bytes written; more than kMaxPayload means the payload did not fit.
  std::size_t size() const noexcept { return n_; }
  bool ok() const noexcept { return n_ <= kMaxPayload; }

 private:
  std::uint8_t* buf_;
  std::size_t n_ = 0;
};

/// Reads little-endian fields; reading past the end yields zeros and clears ok().
class Reader {
 public:
  Reader(const std::uint8_t* buf, std::size_t n) noexcept : buf_(buf), n_(n) {}
  std::uint8_t u8() noexcept {
    if (r_ >= n_) {
      ok_ = false;
      return 0;
    }
    return buf_[r_++];
  }
  std::uint32_t u32() noexcept {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(u8()) << (8 * i);
    return v;
  }
  float f32() noexcept {
    const std::uint32_t bits = u32();
    float v = 0;
    std::memcpy(&v, &bits, 4);
    return v;
  }
  void field(std::uint8_t& v) noexcept { v = u8(); }
  void field(std::uint32_t& v) noexcept { v = u32(); }
  void field(float& v) noexcept { v = f32(); }
  template <class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
  void field(E& v) noexcept {
    v = static_cast<E>(u8());
  }
  template <class... T>
  void fields(T&... v) noexcept {
    (field(v), ...);
  }
  template <class T>
  void array(T* v, int count) noexcept {
    for (int i = 0; i < count; ++i) field(v[i]);
  }
  /// A layout met a value it refuses (a joint count out of range): the
  /// message is not read.
  void fail() noexcept { ok_ = false; }
  bool ok() const noexcept { return ok_; }
  /// True when every byte was read and none was missing.
  bool done() const noexcept { return ok_ && r_ == n_; }

 private:
  const std::uint8_t* buf_;
  std::size_t n_, r_ = 0;
  bool ok_ = true;
};

}  // namespace tendon::pil::link
