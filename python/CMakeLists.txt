# The Python module fpps._fpps (pybind11: in Debian and on PyPI, NumPy
# arrays through its buffer protocol). Built by `pip install .` through
# scikit-build-core, or with -DFPPS_BUILD_PYTHON=ON.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_fpps src/module.cpp)
target_link_libraries(_fpps PRIVATE fpps)
if(SKBUILD)
  install(TARGETS _fpps LIBRARY DESTINATION fpps)
endif()
