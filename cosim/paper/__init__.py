"""The 1990 paper (Chen & Papavassilopoulos) as an application: reproduce its Section 6."""
