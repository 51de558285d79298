"""placeholder"""
def is_bus_logging(path):
    return True
