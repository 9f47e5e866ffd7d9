// numpy .npy files (format 1.0 written; 1.0–3.0 read), so every stage's arrays open in numpy.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

// A C-order array read from or written to .npy.
template <class T>
struct NpyArray {
  std::vector<std::int64_t> shape;
  std::vector<T> data;
};

// The bytes of a .npy file holding `data` with `shape` (C order, little-endian).
std::string encode_npy_f32(const std::vector<std::int64_t>& shape, const float* data);
std::string encode_npy_i64(const std::vector<std::int64_t>& shape, const std::int64_t* data);

// Parses .npy bytes; refuses other dtypes, Fortran order, and sizes that disagree with the shape.
Result<NpyArray<float>> decode_npy_f32(const std::string& bytes, const std::string& path);
Result<NpyArray<std::int64_t>> decode_npy_i64(const std::string& bytes, const std::string& path);

// File versions of the above; writing is atomic (see atomic_file.h).
Status write_npy_f32(const std::string& path, const std::vector<std::int64_t>& shape,
                     const float* data);
Status write_npy_i64(const std::string& path, const std::vector<std::int64_t>& shape,
                     const std::int64_t* data);
Result<NpyArray<float>> read_npy_f32(const std::string& path);
Result<NpyArray<std::int64_t>> read_npy_i64(const std::string& path);

}  // namespace posetree
