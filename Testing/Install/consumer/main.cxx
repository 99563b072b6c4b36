// Links Voxx::IO from an install tree and reads a stack given on the command line.
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkVoxxTIFFStackReader.h"

#include <iostream>

int main(int argc, char* argv[])
{
  if (argc != 2)
  {
    std::cerr << "usage: voxx_consumer STACK\n";
    return 2;
  }
  vtkNew<vtkVoxxTIFFStackReader> reader;
  reader->SetFileName(argv[1]);
  reader->Update();
  int dims[3];
  reader->GetOutput()->GetDimensions(dims);
  std::cout << dims[0] << " " << dims[1] << " " << dims[2] << " "
            << reader->GetNumberOfChannels() << "\n";
  return reader->GetErrorCode() == 0 && reader->GetOutput()->GetNumberOfPoints() > 0 ? 0 : 1;
}
