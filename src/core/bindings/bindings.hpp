// One registration function per part of the core; module.cpp calls them all.
#pragma once

#include <nanobind/nanobind.h>

#include "parasafe/planner.hpp"

namespace parasafe::bindings {

void bind_io(nanobind::module_& m);
void bind_model(nanobind::module_& m);
void bind_control(nanobind::module_& m);
void bind_estimation(nanobind::module_& m);
void bind_detection(nanobind::module_& m);
void bind_reaction(nanobind::module_& m);
void bind_bridge(nanobind::module_& m);
void bind_controller(nanobind::module_& m);

// a _core.FnnClassifier, a _core.OracleClassifier or None as the planner takes it (TypeError otherwise)
ClassifierRef classifier_from(const nanobind::handle& classifier);
void bind_planner(nanobind::module_& m);

}  // namespace parasafe::bindings
