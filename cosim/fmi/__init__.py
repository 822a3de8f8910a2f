"""FMUs in and out: any FMU as a block (importer/), blocks exported as native C FMUs (exporter/)."""
