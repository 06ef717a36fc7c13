# The thesis' engine: WOT torque line (Eq. 2.49) and scaled BSFC map (Eqs. 2.58, 3.1-3.2) with the
# Table 3-2/3-3 values and Appendix A's expanded K_1..K_6, for the operating-point plot (Fig. 3-6).
"""Engine WOT line and BSFC map of the 1997 Ford Ranger's 4.0 L V-6 as the thesis models it.

All values are the thesis' (Table 3-2, Table 3-3, Appendix A), including its rpm -> rad/s factor
0.1047. Speeds in rad/s, torques in N*m, BSFC in g/kWh.
"""
from __future__ import annotations

import numpy as np

RPM_TO_RAD_S = 0.1047                       # Appendix A: omega = rpm * 0.1047
MAX_POWER_W = 160 * 745.7                   # Table 3-2: Pi_e_max = 160 hp
SPEED_AT_MAX_POWER_RAD_S = 4200 * RPM_TO_RAD_S   # Table 3-2: omega_e_o = 4200 rpm
MIN_SPEED_RAD_S = 1000 * RPM_TO_RAD_S       # Table 3-2 / Eq. 2.50: omega_e_min
MAX_SPEED_RAD_S = 5000 * RPM_TO_RAD_S       # Table 3-2 / Eq. 2.50: omega_e_max

# Table 3-3 coefficients [16] of Eq. 2.58 and the input scaling of Eq. 3.2 (omega* = omega / 10,
# T* = 3 (T - 100)), expanded into a polynomial in the unscaled inputs exactly as Appendix A does.
_K1, _K2, _K3, _K4, _K5, _K6 = 437.0, -6.2646, -0.46711, 0.15043, -0.0028646, 0.00053406
K = (
    _K1 - 300 * _K3 + 9 * _K6 * 10000,    # Appendix A: K_1 = 437.0 - 300*-0.46711 + 9*0.00053406*10000
    _K2 / 10 - 30 * _K5,                  # K_2 = -6.2646/10 - 30*-0.0028646
    3 * _K3 - 9 * 200 * _K6,              # K_3 = 3*-0.46711 - 9*200*0.00053406
    _K4 / 100,                            # K_4 = 0.15043/100
    _K5 * 3 / 10,                         # K_5 = -0.0028646*3/10
    _K6 * 9,                              # K_6 = 0.00053406*9
)


def wot_torque_Nm(speed_rad_s):
    """Maximum engine torque at full throttle (Eq. 2.49):
    T'e = Pmax/wo + Pmax*we/wo^2 - Pmax*we^2/wo^3."""
    w = np.asarray(speed_rad_s, dtype=float)
    p, wo = MAX_POWER_W, SPEED_AT_MAX_POWER_RAD_S
    return p / wo + p * w / wo**2 - p * w**2 / wo**3  # Eq. 2.49


def bsfc_g_per_kWh(speed_rad_s, torque_Nm):
    """BSFC ge(we, Te) = K1 + K2 we + K3 Te + K4 we^2 + K5 we Te + K6 Te^2 (Eqs. 2.58, 3.1-3.2)."""
    w = np.asarray(speed_rad_s, dtype=float)
    t = np.asarray(torque_Nm, dtype=float)
    k1, k2, k3, k4, k5, k6 = K
    return k1 + k2 * w + k3 * t + k4 * w * w + k5 * w * t + k6 * t * t  # Eq. 2.58 with Eq. 3.2
