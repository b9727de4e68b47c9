// Runs before every other script of the page: any error is written into #pf-status, where a
// reader sees it and the browser test reads it from the DOM.
(function () {
  "use strict";
  window.pfErrors = [];
  window.pfFail = function (message) {
    window.pfErrors.push(String(message));
    var status = document.getElementById("pf-status");
    if (status) {
      status.setAttribute("data-status", "error");
      status.setAttribute("data-errors", String(window.pfErrors.length));
      status.textContent = "Script error: " + window.pfErrors.join(" | ");
    }
    document.title = "pneuforce report: error";
  };
  window.addEventListener("error", function (event) {
    window.pfFail((event.message || "error") + " (" + (event.filename || "page") + ":" + (event.lineno || 0) + ")");
  });
  window.addEventListener("unhandledrejection", function (event) {
    window.pfFail("unhandled rejection: " + event.reason);
  });
  var consoleError = console.error;
  console.error = function () {
    window.pfFail(Array.prototype.join.call(arguments, " "));
    consoleError.apply(console, arguments);
  };
})();
