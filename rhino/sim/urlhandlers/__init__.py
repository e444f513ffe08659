"""pyserial protocol handlers of rhino-lab (found through `serial.protocol_handler_packages`).

Importing this package registers them, once: `rhino.controller` and
`rhino.sim` both import it, so `serial.serial_for_url("rhinosim://...")`
works whichever the caller imported.
"""

import serial

HANDLER_PACKAGE = __name__
if HANDLER_PACKAGE not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append(HANDLER_PACKAGE)
