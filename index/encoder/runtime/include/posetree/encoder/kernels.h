// The encoder's inference kernels as a table of plain functions, one table per instruction-set
// build. Only this table crosses between builds: no Eigen type, object or inline function does.
#pragma once

#include <cstddef>
#include <cstdint>

#include "posetree/encoder/isa.h"
#include "posetree/encoder/model.h"
#include "posetree/encoder/segments.h"

namespace posetree::encoder {

struct EncodeKernels {
  void* (*create)();       // a workspace (tapes) of this build, owned by this build
  void (*destroy)(void*);  // frees what create made
  // Codes of segs[0..count) into codes' rows (frame f at row f), or with only_frame >= 0 just
  // that frame's code into codes' first row.
  void (*encode)(void* workspace, const EncoderModel<float>& model, const float* poses,
                 const Segment* segs, std::size_t count, float* codes, std::int64_t only_frame);
};

// The table of `isa` (which must be available).
const EncodeKernels& encode_kernels(Isa isa);

// A pointer made by one build's `create` and freed by the same build's `destroy`; move-only.
class BuildState {
 public:
  BuildState() = default;
  ~BuildState() { reset(); }
  BuildState(BuildState&& other) noexcept : state_(other.state_), destroy_(other.destroy_) {
    other.state_ = nullptr;
  }
  BuildState& operator=(BuildState&& other) noexcept {
    if (this != &other) {
      reset();
      state_ = other.state_;
      destroy_ = other.destroy_;
      other.state_ = nullptr;
    }
    return *this;
  }
  BuildState(const BuildState&) = delete;
  BuildState& operator=(const BuildState&) = delete;
  // The state, made by `create` on first use.
  void* get(void* (*create)(), void (*destroy)(void*)) {
    if (state_ == nullptr) {
      state_ = create();
      destroy_ = destroy;
    }
    return state_;
  }
  void reset() {
    if (state_ != nullptr) destroy_(state_);
    state_ = nullptr;
  }

 private:
  void* state_ = nullptr;
  void (*destroy_)(void*) = nullptr;
};

}  // namespace posetree::encoder

// Each build's entry point: the only global symbol its objects define (checked at build time).
extern "C" const posetree::encoder::EncodeKernels* posetree_encoder_kernels_baseline_encode();
extern "C" const posetree::encoder::EncodeKernels* posetree_encoder_kernels_avx2_encode();
extern "C" const posetree::encoder::EncodeKernels* posetree_encoder_kernels_avx512_encode();
