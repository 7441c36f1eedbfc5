# The wheel holds a compiled module (gpcomp/_core*.so), built by CMake: tag it for this platform.
from setuptools import setup
from setuptools.dist import Distribution


class BinaryDistribution(Distribution):
    def has_ext_modules(self):
        return True


setup(distclass=BinaryDistribution)
