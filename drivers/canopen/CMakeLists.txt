# The CANopen CiA 402 master of the drive bus: frame codec, units, SDO client,
# bus load and the master itself (a DrivePort). Firmware rules: no exceptions,
# no RTTI, no heap, no OS header; it talks to a can::CanBus and takes time as
# arguments.
add_library(robotenis_canopen STATIC
  codec.cpp
  units.cpp
  bus_load.cpp
  sdo_client.cpp
  drive_setup.cpp
  cia402_master.cpp
)
target_include_directories(robotenis_canopen PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(robotenis_canopen PUBLIC robotenis_can robotenis_firmware PRIVATE robotenis_warnings)
target_compile_options(robotenis_canopen PRIVATE -fno-exceptions -fno-rtti)
