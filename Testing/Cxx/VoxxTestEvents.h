// Test helper: records the errors, warnings and progress an algorithm reports, and can abort it
// at a given progress fraction.
#pragma once

#include "vtkAlgorithm.h"
#include "vtkCallbackCommand.h"
#include "vtkCommand.h"
#include "vtkExecutive.h"
#include "vtkNew.h"

#include <string>
#include <vector>

namespace voxx_test
{

// Counts events of one kind on an object; optionally aborts the source on progress.
struct EventLog
{
  int errors = 0;
  int warnings = 0;
  std::vector<double> progress;
  std::string lastError;
  std::string allErrors; // every error message, in order
  double abortAt = 2.0; // progress fraction at which to set AbortExecute

  static void Callback(vtkObject* caller, unsigned long event, void* clientData, void* callData)
  {
    auto* self = static_cast<EventLog*>(clientData);
    if (event == vtkCommand::ErrorEvent)
    {
      ++self->errors;
      self->lastError = callData ? static_cast<const char*>(callData) : "";
      self->allErrors += self->lastError + "\n";
    }
    else if (event == vtkCommand::WarningEvent)
    {
      ++self->warnings;
    }
    else if (event == vtkCommand::ProgressEvent)
    {
      const double f = *static_cast<double*>(callData);
      self->progress.push_back(f);
      if (f >= self->abortAt)
      {
        static_cast<vtkAlgorithm*>(caller)->SetAbortExecute(1);
      }
    }
  }

  void Watch(vtkAlgorithm* algorithm)
  {
    this->Command->SetCallback(&EventLog::Callback);
    this->Command->SetClientData(this);
    algorithm->AddObserver(vtkCommand::ErrorEvent, this->Command);
    algorithm->AddObserver(vtkCommand::WarningEvent, this->Command);
    algorithm->AddObserver(vtkCommand::ProgressEvent, this->Command);
    // Pipeline errors are reported by the executive.
    algorithm->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, this->Command);
  }

  vtkNew<vtkCallbackCommand> Command;
};

} // namespace voxx_test
