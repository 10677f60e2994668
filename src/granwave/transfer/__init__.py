"""Paper D's peak contact load transfer coefficients: contact geometry (1-3 numbering, Fig. 3 models) and tables.

The package's top level is geometry and tabulated data and loads no engine; ``transfer.calibration`` runs
the engine on Paper D's models (virtual calibration) and ``transfer.predict`` is the hybrid predictor.
No module here imports the report's set-ups.
"""

from granwave.transfer.geometry import (OutputContact, four_contact_model, model_angles, numbering, output_contacts,
                                        three_contact_model, transmitting, two_contact_model)
from granwave.transfer.tables import (STATED, CoefficientTable, StatedCoefficient, consistency_check, lagrange,
                                      read_csv, stated_table, write_csv)

__all__ = ["OutputContact", "output_contacts", "transmitting", "numbering", "model_angles", "two_contact_model",
           "three_contact_model", "four_contact_model", "CoefficientTable", "StatedCoefficient", "STATED",
           "stated_table", "lagrange", "consistency_check", "read_csv", "write_csv"]
