/* Enhancement only: a summary computed from the rows, a list of links to failing exchanges, the
   "only failing" filter, and click-to-select. The page reads the same without it. */
(function(){
  var body=document.body;
  var rows=document.querySelectorAll('.row.exchange');
  var failing=[];
  rows.forEach(function(r){var v=r.getAttribute('data-verdict');if(v!=='PASS'&&v!=='INAPPLICABLE'){failing.push(r);}});
  var nav=document.getElementById('failing-nav');
  failing.forEach(function(r){
    var run=r.closest('section.run');
    var li=document.createElement('li');var a=document.createElement('a');
    a.href='#'+r.id;a.className='failing-link';
    a.setAttribute('data-target',(run?run.getAttribute('data-run'):'')+'#'+r.getAttribute('data-exchange'));
    a.textContent=(run?run.getAttribute('data-run'):'')+' exchange '+r.getAttribute('data-exchange')+': '+r.getAttribute('data-rules');
    li.appendChild(a);nav.appendChild(li);
  });
  document.getElementById('js-summary').textContent=rows.length+' exchanges, '+failing.length+' with findings';
  document.getElementById('only-failing').addEventListener('change',function(e){
    body.classList.toggle('only-failing',e.target.checked);});
  rows.forEach(function(r){r.addEventListener('click',function(){r.classList.toggle('selected');});});
  body.setAttribute('data-js','ready');
  body.setAttribute('data-failing',String(failing.length));
})();
