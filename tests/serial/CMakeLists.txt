tvp_add_test(test_serial SOURCES test_serial.cpp DEPS tvp::serial)
# qemu-user reserves the guest's address space itself, so RLIMIT_AS cannot make one thread's
# stack fail there (NoDescriptorLeaksWhenTheThreadCannotStart skips under emulation).
if(CMAKE_CROSSCOMPILING)
  target_compile_definitions(test_serial PRIVATE TVP_UNDER_EMULATION=1)
endif()
