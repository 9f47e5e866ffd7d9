// The pose-context auto-encoder's shape and parameters (DESIGN.md, "Pose-context encoder").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "posetree/core/result.h"

namespace posetree::encoder {

// Sizes that fix the parameter layout; stored in every model file.
struct EncoderConfig {
  int input_dim = 48;       // floats per pose
  int hidden = 256;         // LSTM units per direction
  int code_dim = 128;       // size of z
  int decoder_width = 256;  // units of the decoder's two hidden layers
  int context = 30;         // frames before and after t in the reconstructed window
  int segment = 160;        // frames coded per LSTM run (plus context each side), as in training
  int window() const { return 2 * context + 1; }
  int output_dim() const { return window() * input_dim; }
};

// Refuses sizes that are zero, negative or absurd, naming the field.
Status validate_config(const EncoderConfig& config);

// One named matrix (rows x cols, column-major) inside the flat parameter vector.
struct ParamBlock {
  std::string name;
  int rows = 0;
  int cols = 0;
  std::int64_t offset = 0;
  std::int64_t size() const { return static_cast<std::int64_t>(rows) * cols; }
};

// Every parameter block in storage order, as a table so that I/O, Adam and tests iterate it.
enum BlockId {
  kFwdWx,
  kFwdWh,
  kFwdB,  // forward LSTM: gates [i; f; g; o]
  kBwdWx,
  kBwdWh,
  kBwdB,  // backward LSTM
  kCodeW,
  kCodeB,  // z = tanh(W [h_fwd; h_bwd] + b)
  kDec1W,
  kDec1B,  // h1 = relu(W1 z + b1)
  kDec2W,
  kDec2B,  // h2 = relu(W2 [h1; z] + b2)
  kOutW,
  kOutB,  // out = W3 [h2; z] + b3
  kBlockCount
};

struct ParamLayout {
  std::vector<ParamBlock> blocks;  // indexed by BlockId
  std::int64_t total = 0;
};

ParamLayout make_layout(const EncoderConfig& config);

// A model: config, input normalization, and all weights in one flat vector.
template <class S>
struct EncoderModel {
  EncoderConfig config;
  ParamLayout layout;
  std::vector<S> input_mean;  // per input feature
  S input_scale = 1;          // one pooled standard deviation, so constant features stay finite
  std::vector<S> params;
};

// A model of `config` with seeded initial weights (uniform ±1/sqrt(fan-in), forget bias 1).
template <class S>
EncoderModel<S> init_model(const EncoderConfig& config, std::uint64_t seed);

// The same model in another precision (the gradient check runs in double).
template <class To, class From>
EncoderModel<To> cast_model(const EncoderModel<From>& model) {
  EncoderModel<To> out;
  out.config = model.config;
  out.layout = model.layout;
  out.input_mean.assign(model.input_mean.begin(), model.input_mean.end());
  out.input_scale = static_cast<To>(model.input_scale);
  out.params.assign(model.params.begin(), model.params.end());
  return out;
}

}  // namespace posetree::encoder
