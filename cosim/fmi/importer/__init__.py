"""Any FMU (FMI 2.0 / 3.0, CS or ME) as a block, driven through fmpy."""
