/* fmu_core.h: the model behind the FMI wrappers (fmu2.c, fmu3.c) and fmu_common.c in the controller's
 * FMU: its core, pcvcc_fmu.h. The plant's FMU ships plant_fmu/fmu_core.h instead (one FMI runtime,
 * a model per FMU). Hand-written. */
#include "pcvcc_fmu.h"
