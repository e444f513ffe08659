"""pyserial protocol handlers of rhino-lab (found through `serial.protocol_handler_packages`)."""
