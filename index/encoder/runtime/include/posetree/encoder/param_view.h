// Eigen views of the parameter blocks inside a model's (or a gradient's) flat vector.
#pragma once

#include <Eigen/Dense>

#include "posetree/encoder/isa_namespace.h"
#include "posetree/encoder/model.h"

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {

template <class S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <class S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

template <class S>
Eigen::Map<const Mat<S>> block_view(const ParamLayout& layout, const std::vector<S>& flat,
                                    BlockId id) {
  const ParamBlock& b = layout.blocks[id];
  return Eigen::Map<const Mat<S>>(flat.data() + b.offset, b.rows, b.cols);
}

template <class S>
Eigen::Map<Mat<S>> block_view(const ParamLayout& layout, std::vector<S>& flat, BlockId id) {
  const ParamBlock& b = layout.blocks[id];
  return Eigen::Map<Mat<S>>(flat.data() + b.offset, b.rows, b.cols);
}

// A block of a raw flat vector (a gradient buffer the caller owns).
template <class S>
Eigen::Map<Mat<S>> block_view(const ParamLayout& layout, S* flat, BlockId id) {
  const ParamBlock& b = layout.blocks[id];
  return Eigen::Map<Mat<S>>(flat + b.offset, b.rows, b.cols);
}

}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder
