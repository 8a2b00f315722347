// V_i[k] = gamma * V_i[k-1] * (1 - Z_i[k-1]) + sum_j W_ij Z_j[k-1] + I_i;  Z_i[k] = V_i[k] >= theta
//
// Potentials are int16_t scaled by 2^SCPG_FRAC_BITS; gamma = 2^-SCPG_GAMMA_SHIFT is an arithmetic
// right shift (avr-gcc floors negative values, as the golden model does). The synapse lists are
// generated (SCPG_INPUTS_i), so each weight becomes one bit test and one constant add.
#include "network.h"

#define SCPG_SYNAPSE(pre, weight) \
  if (z & (1u << (pre))) v += (int16_t)((weight) * (1 << SCPG_FRAC_BITS));

#define SCPG_NEURON(i)                                                         \
  {                                                                            \
    int16_t v = (z & (1u << (i))) ? 0 : (int16_t)(state.v[i] >> SCPG_GAMMA_SHIFT); \
    SCPG_INPUTS_##i(SCPG_SYNAPSE)                                              \
    v += SCPG_I_EXT_FX_##i;                                                    \
    state.v[i] = v;                                                            \
    if (v >= SCPG_THETA_FX) fired |= (1u << (i));                              \
  }

void network_step(NetworkState &state) {
  const uint16_t z = state.spikes;
  uint16_t fired = 0;
  SCPG_FOR_EACH_NEURON(SCPG_NEURON)
  state.spikes = fired;
}
