#include "posetree/encoder/kernels.h"

#include <cassert>

#include "posetree/encoder/codes.h"

namespace posetree::encoder {

const EncodeKernels& encode_kernels(Isa isa) {
  assert(isa_available(isa));
#if defined(POSETREE_ENCODER_HAVE_AVX2)
  if (isa == Isa::kAvx2) return *posetree_encoder_kernels_avx2_encode();
#endif
#if defined(POSETREE_ENCODER_HAVE_AVX512)
  if (isa == Isa::kAvx512) return *posetree_encoder_kernels_avx512_encode();
#endif
  (void)isa;
  return *posetree_encoder_kernels_baseline_encode();
}

void* EncodeWorkspace::state() {
  const EncodeKernels& k = encode_kernels(isa_);
  return state_.get(k.create, k.destroy);
}

}  // namespace posetree::encoder
