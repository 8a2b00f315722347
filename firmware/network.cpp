// V_i[k] = gamma * V_i[k-1] * (1 - Z_i[k-1]) + sum_j W_ij Z_j[k-1] + I_i;  Z_i[k] = V_i[k] >= theta
//
// Potentials are int16_t scaled by 2^SCPG_FRAC_BITS; gamma = 2^-SCPG_GAMMA_SHIFT is an arithmetic
// right shift (avr-gcc floors negative values, as the golden model does). The synapse lists are
// generated per presynaptic neuron (SCPG_OUTPUTS_j): one bit test per neuron, then one constant
// add per synapse of a neuron that fired. Same arithmetic as scpg.codegen.network.fixed_step.
#include "network.h"

// Pass 1 tests each neuron's spike once: a neuron that fired sends its outputs and forgets its
// potential (the 1 - Z of Eq. 1); a silent one leaks (gamma V). Pass 2 integrates and fires.
#define SCPG_SYNAPSE(post, weight) input[post] += (weight);

#define SCPG_SEND_OR_LEAK(j)                 \
  if (z & (1u << (j))) {                     \
    SCPG_OUTPUTS_##j(SCPG_SYNAPSE)           \
    state.v[j] = 0;                          \
  } else {                                   \
    state.v[j] >>= SCPG_GAMMA_SHIFT;         \
  }

#define SCPG_FIRE(i)                                                                  \
  {                                                                                   \
    const int16_t v = (int16_t)((uint16_t)state.v[i] + scaled(input[i]));            \
    state.v[i] = v;                                                                   \
    if (v >= SCPG_THETA_FX) fired |= (1u << (i));                                     \
  }

// input * 2^SCPG_FRAC_BITS modulo 2^16 (the generator proved the sum fits an int16_t). With 8
// or more fractional bits an int8_t input needs no sign extension: its upper byte is shifted
// out, so adding it is one `add` to the potential's high byte.
static inline uint16_t scaled(scpg_input_t input) {
  if (SCPG_FRAC_BITS >= 8 && sizeof input == 1) return (uint16_t)((uint8_t)input) << SCPG_FRAC_BITS;
  return (uint16_t)input << SCPG_FRAC_BITS;
}

#define SCPG_I_EXT(i) SCPG_I_EXT_##i,

void network_step(NetworkState &state) {
  const uint16_t z = state.spikes;
  scpg_input_t input[SCPG_NEURONS] = {SCPG_FOR_EACH_NEURON(SCPG_I_EXT)};
  SCPG_FOR_EACH_NEURON(SCPG_SEND_OR_LEAK)
  uint16_t fired = 0;
  SCPG_FOR_EACH_NEURON(SCPG_FIRE)
  state.spikes = fired;
}
