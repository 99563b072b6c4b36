# A separate project that uses an installed Voxx through find_package(Voxx).
cmake_minimum_required(VERSION 3.16)
project(VoxxConsumer C CXX)
find_package(Voxx REQUIRED)
add_executable(voxx_consumer main.cxx)
target_link_libraries(voxx_consumer PRIVATE Voxx::IO)
