// expect: the codec cannot take the quantizer's output
// Integer symbols (scale_round) into a codec of real vectors (residual_vq) must not compile, with a message
// that names both roles and says what to pair instead.
#include "acttok/chunk/fixed.hpp"
#include "acttok/codec/residual_vq.hpp"
#include "acttok/normalize/identity.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/tokenizer.hpp"
#include "acttok/transform/dct.hpp"

int main() {
  acttok::tokenizer<acttok::identity_normalizer, acttok::fixed_chunker, acttok::dct2, acttok::scale_round,
                    acttok::residual_vq>
      t;
  (void)t;
}
