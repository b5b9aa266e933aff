# Software of every rule (used with `snakemake --sdm conda`), and the vesicle package
# itself, installed by pip from this repository (a path relative to this file).
channels:
  - conda-forge
dependencies:
  - python >=3.11
  - numpy >=1.26
  - scipy >=1.11
  - xarray >=2024.1
  - netcdf4 >=1.6
  - dask >=2024.1
  - distributed >=2024.1
  - matplotlib >=3.8
  - pandas
  - threadpoolctl >=3.1
  - pyyaml
  - pip
  - pip:
      - ../..
