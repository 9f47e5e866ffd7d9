// The forward pass over a batch of pose sequences, keeping what backpropagation needs.
#pragma once

#include <vector>

#include "posetree/encoder/isa_namespace.h"
#include "posetree/encoder/model.h"
#include "posetree/encoder/param_view.h"

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {

// B sequences padded to the longest; column t*B + b of every tape matrix is step t of sequence b.
struct BatchShape {
  int batch = 0;
  int steps = 0;
  std::vector<int> lengths;
  int col(int t, int b) const { return t * batch + b; }
};

// One LSTM direction; the backward one runs over each sequence reversed.
template <class S>
struct LstmTape {
  Mat<S> gates;   // 4H x TB: activated i, f, g, o
  Mat<S> cells;   // H x TB
  Mat<S> hidden;  // H x TB
};

// Every activation of one forward pass; reused across calls so steady state does not allocate.
template <class S>
struct ForwardTape {
  BatchShape shape;
  Mat<S> x;      // D x TB, normalized poses (zero in padding)
  Mat<S> x_rev;  // the same, each sequence reversed
  LstmTape<S> fwd;
  LstmTape<S> bwd;               // in reversed order
  Mat<S> hcat;                   // 2H x TB: [h_fwd(t); h_bwd(t)] aligned to t, zero in padding
  Mat<S> z;                      // C x TB: the codes
  std::vector<int> decode_cols;  // tape columns whose windows are reconstructed
  Mat<S> cat1;                   // C x M: z of those columns
  Mat<S> cat2;                   // (W + C) x M: [h1; z]
  Mat<S> cat3;                   // (W + C) x M: [h2; z]
  Mat<S> out;                    // O x M: reconstructed windows, normalized units
};

// Copies and normalizes `sequences[b]` (lengths[b] poses of input_dim floats) into the tape.
template <class S>
void load_batch(const EncoderModel<S>& model, const std::vector<const float*>& sequences,
                const std::vector<int>& lengths, ForwardTape<S>& tape);

// Both LSTM directions and the codes z for every step of the loaded batch.
template <class S>
void run_encoder(const EncoderModel<S>& model, ForwardTape<S>& tape);

// Only the code of step t of a loaded batch of one sequence, into `code` (code_dim values):
// each LSTM runs just as far as t, about half of run_encoder's work for a window's centre.
template <class S>
void run_encoder_step(const EncoderModel<S>& model, int t, ForwardTape<S>& tape, S* code);

// The decoder for the tape columns `cols` (after run_encoder).
template <class S>
void run_decoder(const EncoderModel<S>& model, const std::vector<int>& cols, ForwardTape<S>& tape);

}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder
