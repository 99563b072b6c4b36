// VOXX_HOST_DEVICE marks the header-only functions the CPU cores share with their CUDA twins
// (Convolution/ConvolutionArithmetic.h, CMap/IntervoxelGeometry.h): __host__ __device__ under
// nvcc, nothing for a plain C++ compiler.
#ifndef voxx_VoxxHostDevice_h
#define voxx_VoxxHostDevice_h

#if defined(__CUDACC__)
#define VOXX_HOST_DEVICE __host__ __device__
#else
#define VOXX_HOST_DEVICE
#endif

#endif
