# Compiler warning flags shared by every target of the project.
# hhv_warnings(target) makes warnings errors; firmware targets also get the embedded flags.
function(hhv_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                         -Wno-sign-conversion -Werror)
endfunction()

# Flags that keep code honest to the firmware rules: no exceptions, no RTTI.
function(hhv_firmware_flags target)
  target_compile_options(${target} PRIVATE -fno-exceptions -fno-rtti)
endfunction()
