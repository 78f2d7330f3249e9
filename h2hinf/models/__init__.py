"""Models: benchmark plants (COMPleib, published examples) and the ET-LF suspension."""

from ._benchmarks import (ill_conditioned_plant, random_plant, random_stable,
                          robust_siso_design2, third_order_mixed)
from ._compleib import compleib_names, default_data_dir, load_compleib
from ._etlf import (ETLF, ETLFParams, SUSPENSION_SETS, dac_limited_gains, dac_requirement_asd,
                    detailed_disturbance_asd, etlf_problem, fit_wdac,
                    fit_platform_filter, modes_hz, pendulum, platform_asd, wdac)
from ._examples import scherer_ex7

__all__ = ["load_compleib", "compleib_names", "default_data_dir", "scherer_ex7", "ETLF", "ETLFParams", "SUSPENSION_SETS",
           "detailed_disturbance_asd", "etlf_problem", "fit_platform_filter", "modes_hz", "pendulum",
           "platform_asd", "wdac", "dac_limited_gains", "dac_requirement_asd", "fit_wdac",
           "random_stable", "random_plant", "ill_conditioned_plant", "robust_siso_design2",
           "third_order_mixed"]
