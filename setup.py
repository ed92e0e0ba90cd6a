"""Build the compiled protocol decoder; everything else about the package is in pyproject.toml.

mitotiani._protocol_ext wraps the firmware's generated C++ decoder for the host
(host/mitotiani/_protocol_ext.cpp, written by protocol/generate.py). It is optional: without a
C++ compiler the install still succeeds and mitotiani.protocol uses its pure-Python decoder.
"""
from setuptools import Extension, setup

setup(ext_modules=[Extension(
    "mitotiani._protocol_ext",
    sources=["host/mitotiani/_protocol_ext.cpp"],
    depends=["firmware/generated/mitotiani_protocol.h"],
    include_dirs=["firmware/generated"],
    language="c++",
    extra_compile_args=["-std=c++14", "-O2"],
    optional=True,
)])
