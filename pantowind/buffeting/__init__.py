"""pantowind.buffeting: frequency-domain linear buffeting of the catenary (docs/buffeting.md).

```python
table = buffeting_table(case, mean_speeds, intensities)   # a row per (U, I), in seconds
case, speeds, intensities = read_axes("campaigns/chengdu-chongqing-crosswind.toml")
r = buffeting_response(model, state_u.q, U, wind, aero, (alpha, beta))   # one mean speed, I = 1
r.rms_lateral, r.rms_vertical        # (n_nodes,) per unit I; r.peak_lateral(I, T)
```
The time-domain counterpart (the check): :func:`wire_response_time_domain`.
"""

from ._analysis import BuffetingResponse, WireNodes, buffeting_response
from ._case import (
                    COLUMNS,
                    BuffetingTable,
                    buffeting_table,
                    plot_table,
                    read_axes,
                    running_wire,
                    write_table_csv,
)
from ._peak import davenport_peak_factor
from ._response import (
                        StateSpace,
                        modal_covariance,
                        modal_load_spectrum,
                        projected_load_spectra,
                        spectral_grid,
)
from ._settings import BuffetingSettings
from ._system import ModalSystem, modal_system
from ._timedomain import (
                        batch_std,
                        quasi_static_start,
                        record_sampling_error,
                        wire_response_time_domain,
)

__all__ = [
    "COLUMNS",
    "BuffetingResponse",
    "BuffetingSettings",
    "BuffetingTable",
    "ModalSystem",
    "StateSpace",
    "WireNodes",
    "batch_std",
    "buffeting_response",
    "buffeting_table",
    "davenport_peak_factor",
    "modal_covariance",
    "modal_load_spectrum",
    "modal_system",
    "plot_table",
    "projected_load_spectra",
    "quasi_static_start",
    "read_axes",
    "record_sampling_error",
    "running_wire",
    "spectral_grid",
    "wire_response_time_domain",
    "write_table_csv",
]
