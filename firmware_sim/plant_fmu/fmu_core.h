/* fmu_core.h: the model behind the FMI wrappers (fmu2.c, fmu3.c) and fmu_common.c in the plant's FMU:
 * its core, plant_fmu.h (the controller's FMU ships firmware_sim/fmu_core.h instead). Hand-written. */
#include "plant_fmu.h"
