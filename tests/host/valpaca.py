"""An Alpaca device driven in-process, member by member, as alpyca drives one over HTTP: the host
tests' way to run the Alpaca face on a virtual-time stack (tests/host/vstack.py)."""

import numbers

from host.ascom_bridge.alpaca import ImageValue, Params


def _wire(v) -> str:
    """A value as an Alpaca client puts it on the wire (form fields are strings)."""
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        return repr(float(v))
    return str(v)


class VAlpaca:
    """An Alpaca device driven in-process, member by member, the way alpyca drives it over HTTP:
    ``t.Slewing`` is a GET of ``slewing``, ``t.Tracking = True`` a PUT with ``Tracking=True``, the
    parameters as the wire's strings through the same parsing and errors (``host.ascom_bridge.
    errors``' exceptions, not alpyca's). With a VStack the device runs on its virtual clock; the
    HTTP server and alpyca themselves are tested in real time (tests/host/test_alpaca*.py)."""

    def __init__(self, device, client_id: int = 7):
        object.__setattr__(self, "_dev", device)
        object.__setattr__(self, "_client", client_id)
        object.__setattr__(self, "_tid", 0)

    def call(self, method: str, member: str, **params):
        tid = self._tid + 1
        object.__setattr__(self, "_tid", tid)
        pairs = [(k, _wire(v)) for k, v in params.items()]
        pairs += [("ClientID", str(self._client)), ("ClientTransactionID", str(tid))]
        v = self._dev.handle(method, member.lower(), Params(pairs))
        return v.a if isinstance(v, ImageValue) else v

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        return self.call("GET", name)

    def __setattr__(self, name: str, value) -> None:
        self.call("PUT", name, **{name: value})

    # the methods with parameters, named as alpyca names them
    def SlewToCoordinatesAsync(self, ra_h: float, dec_deg: float) -> None:
        self.call("PUT", "slewtocoordinatesasync", RightAscension=ra_h, Declination=dec_deg)

    def SlewToTargetAsync(self) -> None:
        self.call("PUT", "slewtotargetasync")

    def SyncToCoordinates(self, ra_h: float, dec_deg: float) -> None:
        self.call("PUT", "synctocoordinates", RightAscension=ra_h, Declination=dec_deg)

    def SlewToAltAzAsync(self, az_deg: float, alt_deg: float) -> None:
        self.call("PUT", "slewtoaltazasync", Azimuth=az_deg, Altitude=alt_deg)

    def DestinationSideOfPier(self, ra_h: float, dec_deg: float) -> int:
        return self.call("GET", "destinationsideofpier", RightAscension=ra_h, Declination=dec_deg)

    def Park(self) -> None:
        self.call("PUT", "park")

    def Unpark(self) -> None:
        self.call("PUT", "unpark")

    def SetPark(self) -> None:
        self.call("PUT", "setpark")

    def AbortSlew(self) -> None:
        self.call("PUT", "abortslew")

    def FindHome(self) -> None:
        self.call("PUT", "findhome")

    def SlewToAzimuth(self, az_deg: float) -> None:
        self.call("PUT", "slewtoazimuth", Azimuth=az_deg)

    def SyncToAzimuth(self, az_deg: float) -> None:
        self.call("PUT", "synctoazimuth", Azimuth=az_deg)

    def OpenShutter(self) -> None:
        self.call("PUT", "openshutter")

    def CloseShutter(self) -> None:
        self.call("PUT", "closeshutter")

    def PulseGuide(self, direction: int, duration_ms: int) -> None:
        self.call("PUT", "pulseguide", Direction=int(direction), Duration=duration_ms)

    def MoveAxis(self, axis: int, rate_deg_s: float) -> None:
        self.call("PUT", "moveaxis", Axis=int(axis), Rate=float(rate_deg_s))

    def StartExposure(self, duration_s: float, light: bool) -> None:
        self.call("PUT", "startexposure", Duration=float(duration_s), Light=bool(light))

    def Action(self, name: str, parameters: str = ""):
        return self.call("PUT", "action", Action=name, Parameters=parameters)
