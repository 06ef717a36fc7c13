# CMake toolchain for the ECU: arm-none-eabi GCC (Debian gcc-arm-none-eabi) for a Cortex-M4F,
# Thumb-2 with the single-precision FPU and the hard-float ABI; used by the cortex-m4f preset.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar CACHE FILEPATH "Archiver")
set(CMAKE_RANLIB arm-none-eabi-ranlib CACHE FILEPATH "Ranlib")
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "Objcopy")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "Size of an image's sections")
set(CMAKE_NM arm-none-eabi-nm CACHE FILEPATH "Symbol lister")

# Compiler checks cannot link a bare-metal program without a startup file: build a library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(HHV_M4F_CPU_FLAGS "-mthumb -mcpu=cortex-m4 -mfloat-abi=hard -mfpu=fpv4-sp-d16")
# -ffp-contract=off: no fused multiply-add (g++ fuses by default even with -std=c++17), so the
# ECU rounds every operation as the host build does and recorded vectors replay bit for bit.
set(HHV_M4F_CODE_FLAGS "-ffunction-sections -fdata-sections -ffp-contract=off")
set(CMAKE_C_FLAGS_INIT "${HHV_M4F_CPU_FLAGS} ${HHV_M4F_CODE_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT
    "${HHV_M4F_CPU_FLAGS} ${HHV_M4F_CODE_FLAGS} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${HHV_M4F_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${HHV_M4F_CPU_FLAGS} -Wl,--gc-sections")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

# Never pick up host headers or libraries.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
