// One registration function per part of the core; module.cpp calls them all.
#pragma once

#include <nanobind/nanobind.h>

namespace parasafe::bindings {

void bind_io(nanobind::module_& m);
void bind_model(nanobind::module_& m);
void bind_control(nanobind::module_& m);
void bind_estimation(nanobind::module_& m);
void bind_detection(nanobind::module_& m);
void bind_reaction(nanobind::module_& m);
void bind_bridge(nanobind::module_& m);
void bind_planner(nanobind::module_& m);

}  // namespace parasafe::bindings
