#include "posetree/core/npy.h"

#include <cstring>
#include <limits>

#include "posetree/core/atomic_file.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "npy I/O assumes a little-endian host");

namespace posetree {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicSize = 6;
constexpr std::size_t kMaxNpyBytes = std::size_t{1} << 36;
constexpr std::size_t kMaxDims = 8;

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    s += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) s += ", ";
  }
  if (shape.size() == 1) s.pop_back();
  return s + ")";
}

std::int64_t element_count(const std::vector<std::int64_t>& shape) {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::string encode(const char* descr, const std::vector<std::int64_t>& shape, const void* data,
                   std::size_t item_size) {
  std::string header = std::string("{'descr': '") + descr +
                       "', 'fortran_order': False, 'shape': " + shape_text(shape) + ", }";
  // Pad so that the data starts 64-byte aligned, as numpy itself does.
  const std::size_t prefix = kMagicSize + 2 + 2;
  const std::size_t total = (prefix + header.size() + 1 + 63) / 64 * 64;
  header.append(total - prefix - header.size() - 1, ' ');
  header.push_back('\n');
  std::string out(kMagic, kMagicSize);
  out.push_back('\x01');
  out.push_back('\x00');
  const auto len = static_cast<std::uint16_t>(header.size());
  out.push_back(static_cast<char>(len & 0xff));
  out.push_back(static_cast<char>(len >> 8));
  out += header;
  const std::size_t bytes = static_cast<std::size_t>(element_count(shape)) * item_size;
  out.append(static_cast<const char*>(data), bytes);
  return out;
}

// Finds `'key':` in the header dict and returns the position just after it.
std::size_t find_key(const std::string& header, const char* key) {
  const std::string quoted = std::string("'") + key + "'";
  std::size_t at = header.find(quoted);
  if (at == std::string::npos) return std::string::npos;
  at = header.find(':', at + quoted.size());
  return at == std::string::npos ? at : at + 1;
}

void skip_spaces(const std::string& s, std::size_t& i) {
  while (i < s.size() && s[i] == ' ') ++i;
}

struct Header {
  std::string descr;
  bool fortran = false;
  std::vector<std::int64_t> shape;
  std::size_t data_offset = 0;
};

Result<Header> parse_header(const std::string& bytes, const std::string& path) {
  if (bytes.size() < kMagicSize + 4 || bytes.compare(0, kMagicSize, kMagic, kMagicSize) != 0) {
    return Error{path + ": not a .npy file (bad magic)"};
  }
  const auto major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_len = 0;
  std::size_t prefix = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) |
                 (static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8);
    prefix = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) return Error{path + ": truncated .npy header"};
    for (int i = 0; i < 4; ++i) {
      header_len |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    }
    prefix = 12;
  } else {
    return Error{path + ": unsupported .npy format version " + std::to_string(major)};
  }
  if (header_len > bytes.size() - prefix) return Error{path + ": truncated .npy header"};
  const std::string header = bytes.substr(prefix, header_len);
  Header h;
  h.data_offset = prefix + header_len;

  std::size_t i = find_key(header, "descr");
  if (i == std::string::npos) return Error{path + ": .npy header lacks 'descr'"};
  skip_spaces(header, i);
  const std::size_t end = i < header.size() ? header.find(header[i], i + 1) : std::string::npos;
  if (i >= header.size() || (header[i] != '\'' && header[i] != '"') || end == std::string::npos) {
    return Error{path + ": .npy header has a malformed 'descr'"};
  }
  h.descr = header.substr(i + 1, end - i - 1);

  i = find_key(header, "fortran_order");
  if (i == std::string::npos) return Error{path + ": .npy header lacks 'fortran_order'"};
  skip_spaces(header, i);
  h.fortran = header.compare(i, 4, "True") == 0;

  i = find_key(header, "shape");
  if (i == std::string::npos) return Error{path + ": .npy header lacks 'shape'"};
  skip_spaces(header, i);
  if (i >= header.size() || header[i] != '(') return Error{path + ": .npy 'shape' is not a tuple"};
  ++i;
  while (true) {
    skip_spaces(header, i);
    if (i >= header.size()) return Error{path + ": .npy 'shape' is not closed"};
    if (header[i] == ')') break;
    std::int64_t dim = 0;
    bool digits = false;
    while (i < header.size() && header[i] >= '0' && header[i] <= '9') {
      if (dim > (std::numeric_limits<std::int64_t>::max() - 9) / 10) {
        return Error{path + ": .npy shape dimension overflows"};
      }
      dim = dim * 10 + (header[i] - '0');
      digits = true;
      ++i;
    }
    if (!digits) return Error{path + ": .npy 'shape' holds a non-integer"};
    if (h.shape.size() == kMaxDims) return Error{path + ": .npy shape has too many dimensions"};
    h.shape.push_back(dim);
    skip_spaces(header, i);
    if (i < header.size() && header[i] == ',') ++i;
  }
  return h;
}

template <class T>
Result<NpyArray<T>> decode(const std::string& bytes, const std::string& path, const char* descr) {
  Result<Header> parsed = parse_header(bytes, path);
  if (!parsed) return parsed.error();
  const Header& h = parsed.value();
  if (h.descr != descr) {
    return Error{path + ": .npy dtype is '" + h.descr + "', expected '" + descr + "'"};
  }
  if (h.fortran) return Error{path + ": .npy array is in Fortran order; C order expected"};
  std::int64_t count = 1;
  for (std::int64_t d : h.shape) {
    if (d != 0 && count > std::numeric_limits<std::int64_t>::max() / d / 8) {
      return Error{path + ": .npy shape " + shape_text(h.shape) + " is too large"};
    }
    count *= d;
  }
  const std::size_t want = static_cast<std::size_t>(count) * sizeof(T);
  const std::size_t have = bytes.size() - h.data_offset;
  if (have != want) {
    return Error{path + ": .npy data is " + std::to_string(have) + " bytes, shape " +
                 shape_text(h.shape) + " needs " + std::to_string(want) +
                 (have < want ? " (truncated)" : " (trailing bytes)")};
  }
  NpyArray<T> array;
  array.shape = h.shape;
  array.data.resize(static_cast<std::size_t>(count));
  if (want > 0) std::memcpy(array.data.data(), bytes.data() + h.data_offset, want);
  return array;
}

}  // namespace

std::string encode_npy_f32(const std::vector<std::int64_t>& shape, const float* data) {
  return encode("<f4", shape, data, sizeof(float));
}

std::string encode_npy_i64(const std::vector<std::int64_t>& shape, const std::int64_t* data) {
  return encode("<i8", shape, data, sizeof(std::int64_t));
}

Result<NpyArray<float>> decode_npy_f32(const std::string& bytes, const std::string& path) {
  return decode<float>(bytes, path, "<f4");
}

Result<NpyArray<std::int64_t>> decode_npy_i64(const std::string& bytes, const std::string& path) {
  return decode<std::int64_t>(bytes, path, "<i8");
}

Status write_npy_f32(const std::string& path, const std::vector<std::int64_t>& shape,
                     const float* data) {
  return write_file_atomically(path, encode_npy_f32(shape, data));
}

Status write_npy_i64(const std::string& path, const std::vector<std::int64_t>& shape,
                     const std::int64_t* data) {
  return write_file_atomically(path, encode_npy_i64(shape, data));
}

Result<NpyArray<float>> read_npy_f32(const std::string& path) {
  Result<std::string> bytes = read_binary_file(path, kMaxNpyBytes);
  if (!bytes) return bytes.error();
  return decode_npy_f32(bytes.value(), path);
}

Result<NpyArray<std::int64_t>> read_npy_i64(const std::string& path) {
  Result<std::string> bytes = read_binary_file(path, kMaxNpyBytes);
  if (!bytes) return bytes.error();
  return decode_npy_i64(bytes.value(), path);
}

}  // namespace posetree
