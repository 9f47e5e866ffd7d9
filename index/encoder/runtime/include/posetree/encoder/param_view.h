// Eigen views of the parameter blocks inside a model's (or a gradient's) flat vector.
#pragma once

#include <Eigen/Dense>

#include "posetree/encoder/model.h"

namespace posetree::encoder {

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

}  // namespace posetree::encoder
