# Cortex-M4F (STM32F405) code generation, included by tools/cmake/arm-none-eabi.cmake.
# -ffp-contract=off: no fused multiply-add, so float results match the host reference bit for bit.
# -fstack-usage: one .su file per object, summarised by tools/stack_usage.py after the link.
set(INSOLE_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(INSOLE_FW_FLAGS "-ffunction-sections -fdata-sections -ffp-contract=off -fstack-usage -fno-common")
set(CMAKE_C_FLAGS_INIT "${INSOLE_CPU_FLAGS} ${INSOLE_FW_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT
    "${INSOLE_CPU_FLAGS} ${INSOLE_FW_FLAGS} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${INSOLE_CPU_FLAGS}")
# -O2 for the image (size), and -O3 -funroll-loops for the navigation core alone
# (INSOLE_NAV_HOT_FLAGS, firmware/nav/CMakeLists.txt: navigator.cpp and array_fusion.cpp, where the
# per-frame work is): its fixed-size loops of the covariance predict, the updates and the array
# fusion unrolled. -fno-math-errno: sqrtf is the VSQRT instruction alone, without the branch to
# the library for errno on a negative argument (nothing reads errno; the results are the same).
# None of them changes a result: no -ffast-math, no contraction, and the pose records stay
# bit-identical to the host reference (ctest qemu_replay_walk60, qemu_bench_pipeline).
# (A cache entry: CMake appends its own -O3 to the _INIT variables.)
set(CMAKE_C_FLAGS_RELEASE "-O2 -fno-math-errno -DNDEBUG" CACHE STRING "")
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -fno-math-errno -DNDEBUG" CACHE STRING "")
set(INSOLE_NAV_HOT_FLAGS "-O3 -funroll-loops" CACHE STRING "extra flags of the navigation core (hot code)")
set(CMAKE_EXE_LINKER_FLAGS_INIT
    "${INSOLE_CPU_FLAGS} --specs=nano.specs -nostartfiles -Wl,--gc-sections -Wl,--print-memory-usage")
